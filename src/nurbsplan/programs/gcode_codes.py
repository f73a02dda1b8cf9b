"""The G and M codes the G-code reader knows, their modal groups, and a line's words sorted.

Modal groups follow LinuxCNC's *G-code Overview* ("Modal Groups"); G5, G5.1, G5.2 and G5.3
are motion codes (group 1) as in its interpreter. Two codes of one group on a line are an
error, as in LinuxCNC; so is a second word of any other letter (*G-code Overview*,
"Repeated Items"). Every code is one of:

- honoured: the motion codes, G17/G18/G19, G20/G21, G90/G91, G90.1/G91.1, G94, G61, G61.1,
  G64, M2 and M30;
- read and ignored (:data:`IGNORED_G`, :data:`IGNORED_M`): codes that do not change the path
  (spindle, coolant, tool change, dwell, cutter compensation off, the default work offset
  G54, tool length offset G43/G49: the robot's TCP is the job's tool), listed in
  ``Program.ignored``;
- refused (:data:`REFUSED_G`, :data:`REFUSED_M`, :data:`REFUSED_LETTERS`) with the reason:
  what would change the geometry in a way this reader cannot follow.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from nurbsplan.programs.gcode_words import Word, code_name, gcode_error

#: Modal group of every G code the reader accepts (honoured or ignored). Group 0 holds the
#: non-modal G4.
G_GROUP: Mapping[str, int] = {
    **dict.fromkeys(("G0", "G1", "G2", "G3", "G5", "G5.1", "G5.2", "G5.3", "G80"), 1),
    **dict.fromkeys(("G17", "G18", "G19"), 2),
    **dict.fromkeys(("G90", "G91"), 3),
    **dict.fromkeys(("G90.1", "G91.1"), 4),
    "G94": 5,
    **dict.fromkeys(("G20", "G21"), 6),
    "G40": 7,
    **dict.fromkeys(("G43", "G49"), 8),
    **dict.fromkeys(("G98", "G99"), 10),
    "G54": 12,
    **dict.fromkeys(("G61", "G61.1", "G64"), 13),
    **dict.fromkeys(("G96", "G97"), 14),
    "G8": 15,
    "G4": 0,
}

#: G codes read and ignored: they change nothing in the tool path.
IGNORED_G = frozenset({"G4", "G40", "G43", "G49", "G54", "G96", "G97", "G98", "G99", "G8"})

#: Modal group of every M code the reader accepts. M2 and M30 end the program; the others
#: are read and ignored (program pauses, spindle, tool change, coolant, override switches).
M_GROUP: Mapping[str, int] = {
    **dict.fromkeys(("M0", "M1", "M2", "M30", "M60"), 4),
    "M6": 6,
    **dict.fromkeys(("M3", "M4", "M5"), 7),
    **dict.fromkeys(("M7", "M8", "M9"), 8),
    **dict.fromkeys(("M48", "M49"), 9),
}

#: M codes that end the program: LinuxCNC does not read the lines after them.
END_M = frozenset({"M2", "M30"})

#: M codes read and ignored.
IGNORED_M = frozenset(M_GROUP) - END_M

#: At most this many M words on a line (*G-code Overview*, "Repeated Items").
MAX_M_WORDS = 4

_COMP = ("cutter radius compensation is not supported",
         "G40 and a tool path the CAM system has already offset")
_CYCLE = ("canned cycles are not supported", "the cycle written out as G0/G1 moves")
_OFFSET = ("offsets and stored positions change what the coordinates mean, and this reader "
           "cannot know them", "coordinates in the G54 work frame")
_SPINDLE = ("spindle-synchronised motion is not supported", "G1 moves")

#: G codes refused, with why and what is expected instead.
REFUSED_G: Mapping[str, tuple[str, str]] = {
    **dict.fromkeys(("G41", "G42", "G41.1", "G42.1"), _COMP),
    **dict.fromkeys(("G73", "G74", "G76", "G81", "G82", "G83", "G84", "G85", "G86", "G87",
                     "G88", "G89", "G70", "G71", "G71.1", "G71.2", "G72", "G72.1", "G72.2"),
                    _CYCLE),
    **dict.fromkeys(("G10", "G28", "G28.1", "G30", "G30.1", "G52", "G53", "G92", "G92.1",
                     "G92.2", "G92.3", "G55", "G56", "G57", "G58", "G59", "G59.1", "G59.2",
                     "G59.3"), _OFFSET),
    **dict.fromkeys(("G33", "G33.1"), _SPINDLE),
    **dict.fromkeys(("G38.2", "G38.3", "G38.4", "G38.5"), ("probing moves depend on the "
                    "workpiece", "G0/G1 moves")),
    **dict.fromkeys(("G43.1", "G43.2"), ("dynamic tool length offsets move the programmed "
                    "points", "G43 or G49")),
    "G93": ("inverse time feed is not supported", "G94 (units per minute)"),
    "G95": ("feed per spindle revolution is not supported", "G94 (units per minute)"),
    **dict.fromkeys(("G17.1", "G18.1", "G19.1"), ("the UVW planes are not supported",
                    "G17, G18 or G19")),
    "G7": ("lathe diameter mode halves X", "G8 (radius mode)"),
    **dict.fromkeys(("G6.2", "G6.3"), ("LinuxCNC's G6.2 NURBS are not supported",
                    "a G5.2 ... G5.3 NURBS block")),
}  # fmt: skip

#: M codes refused, with why and what is expected instead.
REFUSED_M: Mapping[str, tuple[str, str]] = {
    **{f"M{n}": ("digital and analog I/O waits and outputs are not supported",
                 "a program without M62-M68") for n in range(62, 69)},
    **{f"M{n}": ("saving and restoring the modal state is not supported",
                 "the modes written out") for n in range(70, 74)},
    **{f"M{n}": ("user-defined M codes run programs this reader cannot know",
                 "a program without M100-M199") for n in range(100, 200)},
}  # fmt: skip

#: Letters of words other than G and M that the reader accepts.
LETTERS = frozenset("FSTXYZIJKRPQLH")

#: Letters refused, with why and what is expected instead.
REFUSED_LETTERS: Mapping[str, tuple[str, str]] = {
    **dict.fromkeys("ABC", ("rotary axes are not supported", "X, Y and Z words for the "
                    "position and I J K tool vectors on G0/G1 for the tool axis (from the tip "
                    "towards the spindle, in the program's coordinates)")),
    **dict.fromkeys("UVW", ("the U, V and W axes are not supported", "X, Y and Z words only")),
    "D": ("cutter radius compensation is not supported", "no D word (and G40)"),
}  # fmt: skip

_G_EXPECTED = "a supported G code: G0 G1 G2 G3 G5 G5.1 G5.2 G5.3 G17 G18 G19 G20 G21 G90 " \
              "G91 G90.1 G91.1 G94 G61 G61.1 G64 (or one read and ignored)"  # fmt: skip
_M_EXPECTED = "M2 or M30 (program end), or M0 M1 M3 M4 M5 M6 M7 M8 M9 M48 M49 M60 (ignored)"


@dataclass(frozen=True)
class Block:
    """One line's words, sorted.

    Attributes
    ----------
    where : str
        ``"FILE:LINE"``.
    g : Mapping[int, str]
        The line's G codes by modal group, as canonical names (``{1: "G2", 2: "G18"}``).
    m : tuple of str
        The line's M codes, in order.
    words : Mapping[str, Word]
        The other words by letter.
    """

    where: str
    g: Mapping[int, str]
    m: tuple[str, ...]
    words: Mapping[str, Word]

    def has_axes(self) -> bool:
        """Whether the line has an X, Y or Z word."""
        return any(letter in self.words for letter in "XYZ")


def sort_words(words: tuple[Word, ...], where: str) -> Block:
    """Sort a line's words into a :class:`Block`, refusing unknown and repeated words.

    Raises
    ------
    InvalidInputError
        For a refused or unknown code or letter, two codes of one modal group, more than
        :data:`MAX_M_WORDS` M words, or a letter given twice.
    """
    g: dict[int, str] = {}
    m_groups: dict[int, str] = {}
    letters: dict[str, Word] = {}
    for word in words:
        if word.letter in "GM":
            name = code_name(word)
            refused = (REFUSED_G if word.letter == "G" else REFUSED_M).get(name)
            if refused is not None:
                raise gcode_error(where, name, *refused)
            groups = G_GROUP if word.letter == "G" else M_GROUP
            group = groups.get(name)
            if group is None:
                kind = "G" if word.letter == "G" else "M"
                raise gcode_error(where, word.name, f"unknown or unsupported {kind} code",
                                  _G_EXPECTED if kind == "G" else _M_EXPECTED)  # fmt: skip
            seen = g if word.letter == "G" else m_groups
            if group in seen:
                raise gcode_error(where, name, f"{seen[group]} and {name} on one line are both "
                                  f"in modal group {group}", "one code of each modal group "
                                  "per line")  # fmt: skip
            seen[group] = name
        elif word.letter in REFUSED_LETTERS:
            raise gcode_error(where, word.name, *REFUSED_LETTERS[word.letter])
        elif word.letter not in LETTERS:
            raise gcode_error(where, word.name, f"unknown word letter {word.letter}",
                              "words of the letters G M F S T X Y Z I J K R P Q L H")  # fmt: skip
        elif word.letter in letters:
            raise gcode_error(where, word.name, f"a second {word.letter} word on the line "
                              f"(the first is {letters[word.letter].name})", f"one "
                              f"{word.letter} word per line")  # fmt: skip
        else:
            letters[word.letter] = word
    if len(m_groups) > MAX_M_WORDS:
        raise gcode_error(where, "M", f"{len(m_groups)} M words on one line",
                          f"at most {MAX_M_WORDS}")  # fmt: skip
    m = tuple(name for name in (code_name(w) for w in words if w.letter == "M"))
    return Block(where, g, m, letters)
