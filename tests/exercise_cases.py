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
    "1.2": {
        # the offsets of eq. (1) not turned with the leader's heading
        "offsets not turned": (
            "def nodes_at(t):\n"
            "    theta = w_lead * t\n"
            "    x_lead, y_lead = v_lead / w_lead * np.sin(theta), v_lead / w_lead * (1.0 - np.cos(theta))\n"
            "    return np.column_stack((x_lead + D_n * np.cos(phis), y_lead + D_n * np.sin(phis)))\n"
            "\n"
            "\n"
            "node_speeds = np.linalg.norm(nodes_at(h) - nodes_at(-h), axis=1) / (2 * h)"
        ),
        # the leader turned in place, its own motion forgotten
        "leader not moved": (
            "def nodes_at(t):\n"
            "    theta = w_lead * t\n"
            "    return np.column_stack((D_n * np.cos(theta + phis), D_n * np.sin(theta + phis)))\n"
            "\n"
            "\n"
            "node_speeds = np.linalg.norm(nodes_at(h) - nodes_at(-h), axis=1) / (2 * h)"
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
    "2.2": {
        # the Gaussian's exponent not squared
        "exp(-d / sigma)": "return v_max - (v_max - v_S) * np.exp(-np.asarray(d_S, dtype=float) / sigma)",
        # the normal density's convention, 2 sigma^2
        "2 sigma^2": "return v_max - (v_max - v_S) * np.exp(-(np.asarray(d_S) ** 2) / (2 * sigma**2))",
        # the node's speed forgotten: the robot stops on its node
        "v_S forgotten": "return v_max * (1 - np.exp(-np.asarray(d_S, dtype=float) ** 2 / sigma**2))",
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
    "3.2": {
        # the point taken as the end of the minor axis
        "b = |y'|": (
            "b_point = abs(p_rot[1])\n"
            "q_inside = bool((q_rot[0] / a_1_given) ** 2 + (q_rot[1] / b_point) ** 2 <= 1.0)"
        ),
        # the distance of the point from the centre
        "b = the point's distance": (
            "b_point = float(np.hypot(*p_rot))\n"
            "q_inside = bool((q_rot[0] / a_1_given) ** 2 + (q_rot[1] / b_point) ** 2 <= 1.0)"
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
    "4.2": {
        # the last sample read as the steady state
        "the last sample": (
            "def steady_state(d):\n"
            "    return np.asarray(d, dtype=float)[-1]\n"
            "\n"
            "\n"
            'ratio = steady_state(results["separate"].d_S) / steady_state(results["cooperative"].d_S)'
        ),
        # the mean over the whole run, the approach included
        "the whole run": (
            "def steady_state(d):\n"
            "    return np.asarray(d, dtype=float).mean(axis=0)\n"
            "\n"
            "\n"
            'ratio = steady_state(results["separate"].d_S) / steady_state(results["cooperative"].d_S)'
        ),
        # the worse robot only, one number for the group
        "the worse robot": (
            "def steady_state(d):\n"
            "    d = np.asarray(d, dtype=float)\n"
            "    return d[int(0.9 * len(d)) :].mean(axis=0).max()\n"
            "\n"
            "\n"
            'ratio = steady_state(results["separate"].d_S) / steady_state(results["cooperative"].d_S)'
        ),
        # the ratio turned over: how much pooling keeps, not how much it gains
        "turned over": (
            "def steady_state(d):\n"
            "    d = np.asarray(d, dtype=float)\n"
            "    return d[int(0.9 * len(d)) :].mean(axis=0)\n"
            "\n"
            "\n"
            'ratio = steady_state(results["cooperative"].d_S) / steady_state(results["separate"].d_S)'
        ),
    },
    "5.2": {
        # one wheel's speed over the whole base: half the turn the wheels can give
        "the whole base": (
            "top_turn = robot.wheel_speed_max / robot.wheel_base\n"
            "e_limit_deg = float(np.degrees(top_turn / k_p))\n"
            "v_left = robot.wheel_speed_max - k_p * np.radians(e_limit_deg / 2) * robot.wheel_base / 2"
        ),
        # the limit left in radians
        "radians": (
            "top_turn = 2.0 * robot.wheel_speed_max / robot.wheel_base\n"
            "e_limit_deg = float(top_turn / k_p)\n"
            "v_left = robot.wheel_speed_max - k_p * np.radians(e_limit_deg / 2) * robot.wheel_base / 2"
        ),
        # the robot's v_max taken as the wheels' top speed
        "v_max for the wheels": (
            "top_turn = 2.0 * robot.wheel_speed_max / robot.wheel_base\n"
            "e_limit_deg = float(np.degrees(top_turn / k_p))\n"
            "v_left = robot.v_max - k_p * np.radians(e_limit_deg / 2) * robot.wheel_base / 2"
        ),
        # the whole turn taken off one wheel: omega b instead of omega b / 2
        "omega b": (
            "top_turn = 2.0 * robot.wheel_speed_max / robot.wheel_base\n"
            "e_limit_deg = float(np.degrees(top_turn / k_p))\n"
            "v_left = robot.wheel_speed_max - k_p * np.radians(e_limit_deg / 2) * robot.wheel_base"
        ),
    },
    "6.1": {
        # the Wald interval: the standard error of k/n, not of p
        "Wald interval": (
            "p_hat = k / n\n"
            "half = z * np.sqrt(p_hat * (1 - p_hat) / n)\n"
            "wilson_lo, wilson_hi = p_hat - half, p_hat + half"
        ),
        # one standard error wide, z forgotten
        "z forgotten": (
            "p_hat = k / n\n"
            "centre = (p_hat + 1 / (2 * n)) / (1 + 1 / n)\n"
            "half = 1 / (1 + 1 / n) * np.sqrt(p_hat * (1 - p_hat) / n + 1 / (4 * n**2))\n"
            "wilson_lo, wilson_hi = centre - half, centre + half"
        ),
    },
    "6.2": {
        # the Wald interval's sample size
        "Wald's n": "n_needed = int(np.ceil(z**2 / (4 * margin**2)))",
        # z = 2 for 95 %
        "z = 2": (
            "n_needed = 1\n"
            "while 2 / (1 + 4 / n_needed) * np.sqrt(0.25 / n_needed + 4 / (4 * n_needed**2)) > margin:\n"
            "    n_needed += 1"
        ),
    },
    "7.1": {
        # one robot's beams only
        "one robot": (
            "samples = int(round(paper.duration / paper.dt))\n"
            "readings = samples * len(paper.sensors.directions_deg)\n"
            "p_clean = (1.0 - p) ** readings"
        ),
        # 1 - p n, the first term of the binomial
        "1 - p n": (
            "samples = int(round(paper.duration / paper.dt))\n"
            "readings = samples * paper.n_robots * len(paper.sensors.directions_deg)\n"
            "p_clean = max(0.0, 1.0 - p * readings)"
        ),
    },
    "7.2": {
        # one tail only
        "one tail": "share_beyond = 0.5 * math.erfc(limit / (sigma_noise * math.sqrt(2.0)))",
        # the standard normal's sqrt(2) forgotten
        "sqrt(2) forgotten": "share_beyond = math.erfc(limit / sigma_noise)",
    },
    "8.1": {
        # the rotation forgotten
        "not rotated": (
            "d = np.asarray(points, dtype=float) - np.asarray(center, dtype=float)\n"
            "return (d[:, 0] / a) ** 2 + (d[:, 1] / b) ** 2 <= 1.0 + 1e-12"
        ),
        # rotated by +angle
        "rotated the wrong way": (
            "d = np.asarray(points, dtype=float) - np.asarray(center, dtype=float)\n"
            "c, s = np.cos(angle), np.sin(angle)\n"
            "x_e, y_e = c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]\n"
            "return (x_e / a) ** 2 + (y_e / b) ** 2 <= 1.0 + 1e-12"
        ),
        # the centre forgotten
        "about the origin": (
            "d = np.asarray(points, dtype=float)\n"
            "c, s = np.cos(angle), np.sin(angle)\n"
            "x_e, y_e = c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]\n"
            "return (x_e / a) ** 2 + (y_e / b) ** 2 <= 1.0 + 1e-12"
        ),
    },
    "8.2": {
        # the ellipse inscribed in the box, the half-sides as semi-axes
        "the inscribed ellipse": (
            "circle = np.pi * (length**2 + width**2) / 4\n"
            "ellipse = np.pi * (length / 2) * (width / 2)\n"
            "return circle / ellipse"
        ),
        # the circle over the long side, not the diagonal
        "the long side as diameter": (
            "circle = np.pi * (length / 2) ** 2\n"
            "ellipse = np.pi * (length / np.sqrt(2)) * (width / np.sqrt(2))\n"
            "return circle / ellipse"
        ),
        # the sides taken as semi-axes
        "the sides as semi-axes": (
            "circle = np.pi * (length**2 + width**2) / 4\n"
            "ellipse = np.pi * length * width\n"
            "return circle / ellipse"
        ),
        # the ellipse's area over the circle's
        "turned over": (
            "circle = np.pi * (length**2 + width**2) / 4\n"
            "ellipse = np.pi * (length / np.sqrt(2)) * (width / np.sqrt(2))\n"
            "return ellipse / circle"
        ),
    },
    "9.1": {
        # the angles taken as radians
        "degrees as radians": (
            "phi = np.asarray(six.phi_deg)\n"
            "nodes = np.column_stack((np.asarray(six.D) * np.cos(phi), np.asarray(six.D) * np.sin(phi)))\n"
            "gaps = np.linalg.norm(nodes[:, None, :] - nodes[None, :, :], axis=-1)\n"
            "closest = gaps[np.triu_indices(len(nodes), 1)].min()\n"
            "fits = bool(closest > 2 * R_R)"
        ),
        # the arc between neighbours instead of the chord
        "arc, not chord": (
            "closest = float(np.min(np.abs(np.diff(np.radians(sorted(six.phi_deg))))) * six.D[0])\n"
            "fits = bool(closest > 2 * R_R)"
        ),
    },
    "9.2": {
        # the node's angle from the leader, not the leader's from the node
        "not turned": (
            "bearings_deg = np.asarray(six.phi_deg, dtype=float)\n"
            "in_fan = bool(np.all(np.abs(bearings_deg) <= fan_half))"
        ),
        # radians left as they are
        "radians": (
            "phi_six = np.radians(six.phi_deg)\n"
            "bearings_deg = np.arctan2(-np.sin(phi_six), -np.cos(phi_six))\n"
            "in_fan = bool(np.all(np.abs(bearings_deg) <= fan_half))"
        ),
    },
    "10.2": {
        # the fraction read instead of its interval
        "by the fraction": 'return "holds" if fraction > 0.5 else "fails"',
        # an interval touching one half taken as deciding
        "one half included": 'return "holds" if lo >= 0.5 else "fails" if hi <= 0.5 else "undecided"',
    },
    "11.1": {
        # every point joined to the cluster's first point only (complete-linkage-like)
        "joined to the first point": (
            "pts = np.asarray(points, dtype=float)\n"
            "left, count = list(range(len(pts))), 0\n"
            "while left:\n"
            "    first = left[0]\n"
            "    left = [j for j in left if np.linalg.norm(pts[j] - pts[first]) >= gap]\n"
            "    count += 1\n"
            "return count"
        ),
        # points within the gap counted as one cluster each pair: n minus the close pairs
        "close pairs subtracted": (
            "pts = np.asarray(points, dtype=float)\n"
            "close = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=-1) <= gap\n"
            "return len(pts) - int((close.sum() - len(pts)) // 2)"
        ),
    },
    "11.2": {
        # the cluster's centre within the gate, not any of its points
        "the centre": (
            "pts, labels = np.asarray(points, dtype=float), np.asarray(cluster)\n"
            "centres = {int(c): pts[labels == c].mean(axis=0) for c in set(labels.tolist())}\n"
            "return sorted(c for c, p in centres.items() if np.hypot(*(p - np.asarray(prediction))) < gate)"
        ),
        # a point on the gate counted as within it
        "on the gate": (
            "near = np.linalg.norm(np.asarray(points) - np.asarray(prediction), axis=1) <= gate\n"
            "return sorted({int(c) for c in np.asarray(cluster)[near]})"
        ),
        # the nearest cluster alone
        "the nearest only": (
            "d = np.linalg.norm(np.asarray(points, dtype=float) - np.asarray(prediction), axis=1)\n"
            "return [int(np.asarray(cluster)[np.argmin(d)])]"
        ),
    },
    "12.2": {
        # the clearance forgotten
        "the ellipse's own radius": "R_circ = obstacle[2]\nratio = R_circ**2 / (A * B)",
        # the clearance added to the minor axis
        "b + c": "R_circ = obstacle[3] + clearance\nratio = R_circ**2 / (A * B)",
        # the radius ratio, not the areas'
        "radii, not areas": "R_circ = obstacle[2] + clearance\nratio = R_circ / np.sqrt(A * B)",
    },
    "12.1": {
        # the circular cycle's rotation, m y and -m x, on the ellipse
        "rotation not scaled": (
            "x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)\n"
            "pull = mu * (1.0 - x**2 / A**2 - y**2 / B**2)\n"
            "return m * y + pull * x, -m * x + pull * y"
        ),
        # the sign of m turned
        "counter-clockwise for m = +1": (
            "x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)\n"
            "pull = mu * (1.0 - x**2 / A**2 - y**2 / B**2)\n"
            "return -m * (A / B) * y + pull * x, m * (B / A) * x + pull * y"
        ),
        # the pull of a circle of radius A
        "circular pull": (
            "x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)\n"
            "pull = mu * (1.0 - (x**2 + y**2) / A**2)\n"
            "return m * (A / B) * y + pull * x, -m * (B / A) * x + pull * y"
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
