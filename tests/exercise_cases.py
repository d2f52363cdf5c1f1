"""The plausible wrong methods of each exercise, written down as test cases.

``WRONG[label]`` maps a wrong method's name to the code a student might put in place of the
exercise's ``### BEGIN SOLUTION`` ... ``### END SOLUTION`` block (at the block's indentation).
Each must fail the exercise's check with an AssertionError whose message names no digit of the
right answer (tests/test_exercises.py), and lose the exercise's points when nbgrader grades it
(tests/test_nbgrader_course.py).
"""

WRONG = {
    "1.1": {
        # the speed of the leader, not of the node: the offset's rotation is forgotten
        "the leader's speed": "node_speed = v_MT\nnode_turn_rate = omega_MT",
        # the leader's kinematics substituted after the first differentiation only
        "unicycle substituted once": (
            "x_S = x_MT + D_i * sp.cos(theta_MT + Phi_i)\n"
            "y_S = y_MT + D_i * sp.sin(theta_MT + Phi_i)\n"
            "dx_S, dy_S = (p.diff(t).subs(unicycle) for p in (x_S, y_S))\n"
            "ddx_S, ddy_S = (q.diff(t) for q in (dx_S, dy_S))\n"
            "node_speed = sp.sqrt(sp.simplify(sp.expand(dx_S**2 + dy_S**2)))\n"
            "node_turn_rate = sp.simplify((dx_S * ddy_S - dy_S * ddx_S) / (dx_S**2 + dy_S**2))"
        ),
    },
    "2.1": {
        # the node's world position, not in robot 1's frame
        "world frame": "x_S1, y_S1 = result.target[k_ex, 0]",
        # the leader's offset translated into the robot's frame but not rotated
        "not rotated": (
            "x_L, y_L, theta_L = result.leader[k_ex]\n"
            "x_1, y_1, theta_1 = result.pose[k_ex, 0]\n"
            "theta_MT1 = theta_L - theta_1\n"
            "x_S1 = (x_L - x_1) + D_1 * np.cos(theta_MT1 + Phi_1)\n"
            "y_S1 = (y_L - y_1) + D_1 * np.sin(theta_MT1 + Phi_1)"
        ),
        # rotated by +theta_1 instead of -theta_1
        "rotated the wrong way": (
            "x_L, y_L, theta_L = result.leader[k_ex]\n"
            "x_1, y_1, theta_1 = result.pose[k_ex, 0]\n"
            "c, s = np.cos(theta_1), np.sin(theta_1)\n"
            "x_MT1 = c * (x_L - x_1) - s * (y_L - y_1)\n"
            "y_MT1 = s * (x_L - x_1) + c * (y_L - y_1)\n"
            "x_S1 = x_MT1 + D_1 * np.cos(theta_L - theta_1 + Phi_1)\n"
            "y_S1 = y_MT1 + D_1 * np.sin(theta_L - theta_1 + Phi_1)"
        ),
    },
    "3.1": {
        # eq. (22) forgotten: a is a_1 (half the farthest pair), b is a_2, whichever is larger
        "eq. (22) forgotten": (
            "d_ij = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=-1)\n"
            "p, q = np.unravel_index(np.argmax(d_ij), d_ij.shape)\n"
            "center_hand = 0.5 * (pts[p] + pts[q])\n"
            "a_1 = 0.5 * d_ij[p, q]\n"
            "Omega = np.arctan2(pts[q, 1] - pts[p, 1], pts[q, 0] - pts[p, 0])\n"
            "rotation = np.array([[np.cos(Omega), np.sin(Omega)], [-np.sin(Omega), np.cos(Omega)]])\n"
            "x_r, y_r = rotation @ (pts - center_hand).T\n"
            "off = np.abs(y_r) > eps\n"
            "b_i = np.abs(y_r[off]) * a_1 / np.sqrt(a_1**2 - x_r[off] ** 2)\n"
            "a_hand, b_hand = a_1, b_i.max()"
        ),
        # the centroid for the centre and the largest |y'| for b, eq. (20) not applied
        "centroid and no eq. (20)": (
            "center_hand = pts.mean(axis=0)\n"
            "d_ij = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=-1)\n"
            "a_hand = 0.5 * d_ij.max()\n"
            "b_hand = np.abs(pts - center_hand)[:, 1].max()"
        ),
    },
    "4.1": {
        # "from which ... until the end" read as "the first time both are inside"
        "first time inside": (
            "inside = (np.asarray(d) < threshold).all(axis=1)\nreturn t[np.flatnonzero(inside)[0]]"
        ),
        # one robot is enough
        "any robot": (
            "outside = (np.asarray(d) >= threshold).all(axis=1)\n"
            "last_out = np.flatnonzero(outside)\n"
            "return t[last_out[-1] + 1] if len(last_out) else t[0]"
        ),
        # the last time outside, not the first time after it
        "last time outside": (
            "outside = (np.asarray(d) >= threshold).any(axis=1)\nreturn t[np.flatnonzero(outside)[-1]]"
        ),
    },
}

PLACEHOLDER = ("# YOUR CODE HERE", "raise NotImplementedError()")


def fill(source: str, block: str) -> str:
    """``source`` (a solution cell, full or as released) with its solution region, the
    BEGIN/END block or the placeholder's two lines, replaced by ``block`` at its indentation."""
    lines, out, k = source.splitlines(), [], 0
    while k < len(lines):
        line, marker = lines[k], lines[k].strip()
        if marker in ("### BEGIN SOLUTION", PLACEHOLDER[0]):
            indent = line[: len(line) - len(line.lstrip())]
            out.extend(indent + part if part else part for part in block.splitlines())
            end = "### END SOLUTION" if marker == "### BEGIN SOLUTION" else PLACEHOLDER[1]
            while lines[k].strip() != end:
                k += 1
        else:
            out.append(line)
        k += 1
    return "\n".join(out) + ("\n" if source.endswith("\n") else "")


def solution_block(source: str) -> str:
    """The lines between the BEGIN and END markers of a full solution cell, dedented."""
    import textwrap

    lines = source.splitlines()
    begin = next(i for i, line in enumerate(lines) if line.strip() == "### BEGIN SOLUTION")
    end = next(i for i, line in enumerate(lines) if line.strip() == "### END SOLUTION")
    return textwrap.dedent("\n".join(lines[begin + 1 : end]))
