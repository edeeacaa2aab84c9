"""Parser for the Spot-like text syntax.

Grammar, loosest binding first (``U`` and ``->`` group to the right)::

    implies := or (("->" | "=>") implies)?      # "=>" is DeepLTL's spelling of "->"
    or      := and ("|" and)*
    and     := until ("&" until)*
    until   := unary ("U" until)?
    unary   := ("!" | "X" | "F" | "G") unary | atom
    atom    := prop | "true" | "false" | "(" implies ")"
"""

from __future__ import annotations

from dataclasses import dataclass

from lotus.ltl.formula import (
    FALSE,
    OPERATORS,
    TRUE,
    Always,
    And,
    Eventually,
    Formula,
    Implies,
    Next,
    Not,
    Or,
    Until,
    prop,
)


class LTLSyntaxError(ValueError):
    """A formula's text could not be parsed; the message points at the offending position."""

    def __init__(self, text: str, position: int, problem: str) -> None:
        self.text = text
        self.position = position
        self.problem = problem
        caret = " " * position + "^"
        super().__init__(f"{problem} at position {position}:\n  {text}\n  {caret}")

    def __reduce__(self) -> tuple[type[LTLSyntaxError], tuple[str, int, str]]:
        # The default (class, self.args) would call __init__ with the message alone and fail, so
        # the error could not cross a process boundary (multiprocessing workers, vector envs).
        return (type(self), (self.text, self.position, self.problem))


@dataclass(frozen=True, slots=True)
class _Token:
    kind: str  # "prop", "const", "op", "(", ")", "end"
    value: str
    position: int


_SYMBOLS = (("->", "->"), ("=>", "->"), ("&&", "&"), ("||", "|"),
            ("!", "!"), ("~", "!"), ("&", "&"), ("|", "|"), ("(", "("), (")", ")"))
_TEMPORAL_LETTERS = "XFGU"
_CONSTANTS = {"true": "true", "false": "false", "True": "true", "False": "false"}


def _tokenize(text: str) -> list[_Token]:
    tokens: list[_Token] = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c.isspace():
            i += 1
            continue
        symbol = next(((s, v) for s, v in _SYMBOLS if text.startswith(s, i)), None)
        if symbol is not None:
            kind = symbol[1] if symbol[1] in "()" else "op"
            tokens.append(_Token(kind, symbol[1], i))
            i += len(symbol[0])
            continue
        if c.isalpha() or c == "_":
            j = i + 1
            while j < n and (text[j].isalnum() or text[j] == "_"):
                j += 1
            word = text[i:j]
            if word in _CONSTANTS:
                tokens.append(_Token("const", _CONSTANTS[word], i))
            elif "a" <= c <= "z":
                if not all(ch == "_" or "a" <= ch <= "z" or "0" <= ch <= "9" for ch in word):
                    bad = next(k for k, ch in enumerate(word) if not ("a" <= ch <= "z"
                               or "0" <= ch <= "9" or ch == "_"))
                    raise LTLSyntaxError(
                        text, i + bad,
                        f"proposition {word!r} contains {word[bad]!r}: expected a proposition "
                        "matching [a-z][a-z0-9_]*",
                    )
                if word in OPERATORS:  # prop() refuses these; say where, as a syntax error
                    raise LTLSyntaxError(
                        text, i,
                        f"{word!r} is an operator name, not a proposition: expected a proposition "
                        "(operators are written ! & | -> X F G U)",
                    )
                tokens.append(_Token("prop", word, i))
            elif _temporal_prefix(word):
                # Spot style: "GFa" reads as "G F a"; each leading letter is its own operator.
                k = _temporal_prefix(word)
                tokens.extend(_Token("op", ch, i + m) for m, ch in enumerate(word[:k]))
                j = i + k
            else:
                raise LTLSyntaxError(
                    text, i,
                    f"unexpected {word!r}: expected a lower-case proposition ([a-z][a-z0-9_]*), "
                    "true, false or a temporal operator (X, F, G, U)",
                )
            i = j
            continue
        raise LTLSyntaxError(
            text, i,
            f"unknown operator {c!r}: expected a proposition, true, false, '!', 'X', 'F', 'G', "
            "'U', '&', '|', '->' or parentheses",
        )
    tokens.append(_Token("end", "", n))
    return tokens


def _temporal_prefix(word: str) -> int:
    """Length of the leading run of X/F/G/U letters, if the rest is empty or a proposition."""
    k = 0
    while k < len(word) and word[k] in _TEMPORAL_LETTERS:
        k += 1
    rest = word[k:]
    return k if k and (not rest or "a" <= rest[0] <= "z") else 0


class _Parser:
    def __init__(self, text: str) -> None:
        self.text = text
        self.tokens = _tokenize(text)
        self.index = 0

    @property
    def current(self) -> _Token:
        return self.tokens[self.index]

    def _advance(self) -> _Token:
        token = self.tokens[self.index]
        self.index += 1
        return token

    def _at_op(self, symbol: str) -> bool:
        token = self.current
        return token.kind == "op" and token.value == symbol

    def _fail(self, expected: str) -> LTLSyntaxError:
        token = self.current
        found = "end of input" if token.kind == "end" else repr(token.value)
        return LTLSyntaxError(self.text, token.position, f"expected {expected}, found {found}")

    def parse(self) -> Formula:
        if self.current.kind == "end":
            raise LTLSyntaxError(self.text, 0, "empty formula: expected a proposition or operator")
        result = self._implies()
        token = self.current
        if token.kind != "end":
            if token.kind == ")":
                raise LTLSyntaxError(
                    self.text, token.position,
                    "unbalanced ')': no '(' opens it; expected a binary operator or the end",
                )
            raise LTLSyntaxError(
                self.text, token.position,
                f"unexpected {token.value!r} after a complete formula (trailing input); "
                "expected a binary operator or the end",
            )
        return result

    def _implies(self) -> Formula:
        left = self._or()
        if self._at_op("->"):
            self._advance()
            return Implies(left, self._implies())
        return left

    def _or(self) -> Formula:
        operands = [self._and()]
        while self._at_op("|"):
            self._advance()
            operands.append(self._and())
        return Or(*operands) if len(operands) > 1 else operands[0]

    def _and(self) -> Formula:
        operands = [self._until()]
        while self._at_op("&"):
            self._advance()
            operands.append(self._until())
        return And(*operands) if len(operands) > 1 else operands[0]

    def _until(self) -> Formula:
        left = self._unary()
        if self._at_op("U"):
            self._advance()
            return Until(left, self._until())
        return left

    def _unary(self) -> Formula:
        token = self.current
        if token.kind == "op" and token.value in ("!", "X", "F", "G"):
            self._advance()
            operand = self._unary()
            return {"!": Not, "X": Next, "F": Eventually, "G": Always}[token.value](operand)
        return self._atom()

    def _atom(self) -> Formula:
        token = self.current
        if token.kind == "prop":
            self._advance()
            return prop(token.value)
        if token.kind == "const":
            self._advance()
            return TRUE if token.value == "true" else FALSE
        if token.kind == "(":
            self._advance()
            inner = self._implies()
            if self.current.kind != ")":
                if self.current.kind == "end":
                    raise LTLSyntaxError(
                        self.text, token.position,
                        "unbalanced '(': it is never closed; expected ')'",
                    )
                raise self._fail("')' or a binary operator")
            self._advance()
            return inner
        raise self._fail("a proposition, true, false, a unary operator or '('")


def parse(text: str) -> Formula:
    """Parse ``text`` into an interned :class:`Formula`; raise :class:`LTLSyntaxError` if bad."""
    if not isinstance(text, str):
        raise TypeError(f"parse expects a string, got {type(text).__name__}")
    return _Parser(text).parse()
