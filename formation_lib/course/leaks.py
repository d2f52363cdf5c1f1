"""What the student edition must not hold, recognised in any text of a notebook.

Two kinds of text give a solution away, and :mod:`formation_lib.course.student` refuses both:

* **A marker lookalike**: a line that a reader or an editor would take for ``### BEGIN
  SOLUTION`` or ``### END SOLUTION`` but that the builder would not strip. A line is
  compared after :func:`fold`: Unicode NFKC, then the format characters (``Cf``: zero-width
  spaces and joiners, the byte-order mark, the soft hyphen) and combining marks removed, a
  few letters of other scripts drawn like the Latin ones (Cyrillic ``Е``, Greek ``Ο``, ...)
  replaced by them, case folded, and every space, underscore, dash or other connector made a
  single space. It looks like a marker when ``begin`` or ``end``, not preceded by a letter or
  digit, is followed by ``solution`` with nothing or separators in between: ``BEGIN_SOLUTION``,
  ``# BEGIN-SOLUTION``, ``begin solution``, ``BEGIN\\u200b SOLUTION``, ``ENDSOLUTIONS`` all
  do; ``append(solution)`` and ``backend_solution`` do not. The letter table is a few of
  Unicode's confusables, not all of them.

* **A solution line**: a line strictly inside a BEGIN/END block, or its code without its
  trailing comment, found again anywhere the student can read. Lines are compared as runs of
  tokens (:func:`squash`: NFKC, format characters removed, then words and single symbols;
  case kept), so re-spacing a line or slipping a zero-width space into it does not hide it.
  A line found whole counts, and so does one of at least :data:`MIN_EMBEDDED` tokens found
  inside a longer line (``# answer = 2 * x``, ``Hint: `answer = 2 * x` ``); a shorter one
  such as ``n = 3`` counts only whole, so that ``plot(n=3)`` elsewhere is not taken for it.
  Lines that carry nothing of an answer (brackets, keywords alone such as ``else:`` or
  ``pass``) are not compared. An answer written differently (``answer = x + x``) is not
  recognised: text can only be matched as text.
"""

from __future__ import annotations

import keyword
import re
import unicodedata

#: Letters of other scripts drawn like the Latin letters of "begin", "end" and "solution".
_CONFUSABLE = str.maketrans(
    {
        "\u0392": "b", "\u0412": "b", "\u0432": "b", "\u0415": "e", "\u0435": "e", "\u0395": "e",
        "\u0406": "i", "\u0456": "i", "\u0399": "i", "\u03b9": "i", "\u039d": "n",
        "\u0405": "s", "\u0455": "s", "\u041e": "o", "\u043e": "o", "\u039f": "o", "\u03bf": "o",
        "\u0422": "t", "\u03a4": "t", "\u04c0": "l", "\u0261": "g", "\u050c": "g",
    }
)  # fmt: skip
_SEPARATORS = frozenset({"Zs", "Zl", "Zp", "Pc", "Pd"})
_MARKER = re.compile(r"(?<!\w)(begin|end) ?solution")
#: A solution line of at least this many tokens is also found inside a longer line.
MIN_EMBEDDED = 5
_TOKEN = re.compile(r"\w+|[^\w\s]")
_SILENT = frozenset("()[]{}:,;.#\\")


def fold(text: str) -> str:
    """``text`` in the form marker lookalikes are matched in (see the module notes)."""
    text = unicodedata.normalize("NFKD", unicodedata.normalize("NFKC", text))
    kept = (c for c in text if unicodedata.category(c) not in ("Cf", "Mn", "Me"))
    text = "".join(kept).translate(_CONFUSABLE).casefold()
    spaced = "".join(" " if c.isspace() or unicodedata.category(c) in _SEPARATORS else c for c in text)
    return " ".join(spaced.split())


def looks_like_marker(line: str) -> bool:
    """Whether ``line`` reads as a BEGIN or END SOLUTION marker, exact or not."""
    return _MARKER.search(fold(line)) is not None


def squash(line: str) -> str:
    """``line`` as the run of its tokens (see the module notes), each closed by a NUL, so that
    one squashed line is inside another exactly when its tokens are."""
    text = "".join(c for c in unicodedata.normalize("NFKC", line) if unicodedata.category(c) != "Cf")
    return "".join(f"\0{token}" for token in _TOKEN.findall(text)) + "\0" if text.strip() else ""


def code_of(line: str) -> str:
    """The code of a solution line, its trailing comment left out (for a copy without it)."""
    tokens = _TOKEN.findall(unicodedata.normalize("NFKC", line))
    return " ".join(tokens[: tokens.index("#")]) if "#" in tokens else line


def tells(line: str) -> bool:
    """Whether a solution line carries something of the answer (a name other than a keyword,
    a number, an operator), so that finding it elsewhere is a leak."""
    tokens = [t for t in squash(line).split("\0") if t]
    return any(t not in _SILENT and not keyword.iskeyword(t) for t in tokens)


def found(secret: str, line: str) -> bool:
    """Whether the squashed solution line ``secret`` shows in the squashed ``line``."""
    return line == secret or (secret.count("\0") - 1 >= MIN_EMBEDDED and secret in line)


def strings(node):
    """Every string value in a JSON-like tree, depth first (its keys are the format's own)."""
    if isinstance(node, str):
        yield node
    elif isinstance(node, dict):
        for value in node.values():
            yield from strings(value)
    elif isinstance(node, (list, tuple)):
        for value in node:
            yield from strings(value)


def first_leak(texts, secrets: dict):
    """The first place a solution line or a marker lookalike shows, as a message; None if none.

    ``texts`` are pairs ``(where, text)``, the text as a student would get it; ``secrets``
    maps each :func:`squash`-ed solution line to the place it comes from, for the message.
    """
    for where, text in texts:
        for number, line in enumerate(text.splitlines(), 1):
            if looks_like_marker(line):
                return f"{where}, line {number}: {shown(line)} looks like a solution marker"
            plain = squash(line)
            hit = next((s for s in secrets if found(s, plain)), None) if plain else None
            if hit is not None:
                return f"{where}, line {number}: {shown(line)} gives away {secrets[hit]}"
    return None


def shown(line: str, limit: int = 80) -> str:
    text = repr(line.strip())
    return text if len(text) <= limit else text[: limit - 4] + "...'"
