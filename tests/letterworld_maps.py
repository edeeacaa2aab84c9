"""The hand-built LetterWorld map shared by the env and task-wrapper tests."""

UP, DOWN, LEFT, RIGHT = 0, 1, 2, 3
PROPS = tuple("abcdefghijkl")
# a and b right of the start, c below it, d and e across the edges (left and up).
MAP = [
    ".ab...d",
    "c......",
    ".......",
    ".......",
    ".......",
    ".......",
    "e......",
]
