"""The boundary between offsetik and the code that calls it.

Two things every public entry point does the same way:

* :func:`keyword_options` makes a misspelt keyword option an
  :class:`~offsetik.errors.UnknownOptionError` that names the function and lists the options
  it takes (with the nearest match), instead of Python's bare ``TypeError``; the decorated
  function keeps its signature and docstring for ``help()``.
* :func:`warn` issues a warning attributed to the caller's line, the first stack frame
  outside the offsetik package, however deep inside offsetik it was raised.
"""

from __future__ import annotations

import difflib
import functools
import inspect
import os
import sys
import warnings
from typing import Any, Callable, TypeVar

from .errors import UnknownOptionError

_F = TypeVar("_F", bound=Callable[..., Any])

__all__ = ["did_you_mean", "keyword_options", "option_names", "warn"]

_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__)) + os.sep


def option_names(fn, *, required: bool = False) -> tuple[str, ...]:
    """The options of ``fn``: its keyword parameters with a default, in signature order
    (with ``required=True`` also those without one, ``self`` excluded)."""
    fn = inspect.unwrap(fn)
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return tuple(n for n, p in inspect.signature(fn).parameters.items()
                 if p.kind in kinds and n != "self"
                 and (required or p.default is not inspect.Parameter.empty))


def unknown_option(where: str, name: str, valid) -> UnknownOptionError:
    """The error for keyword ``name`` given to ``where``, which takes ``valid``."""
    valid = tuple(valid)
    close = [v for v in valid if name.startswith(v) or v.startswith(name)]
    close = close or difflib.get_close_matches(name, valid, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return UnknownOptionError(
        f"{where}() got an unknown option {name!r}{hint}; its options are: {', '.join(valid)}",
        option=name, valid=valid)


def did_you_mean(word: str, choices, what: str = "") -> str:
    """``" (did you mean 'x'?)"`` for the one of ``choices`` nearest ``word`` (a misspelt
    name: a robot, a link, an option), or ``""`` when none is near.

    Parameters
    ----------
    word : str
        What was given.
    choices : iterable of str
        What could have been meant.
    what : str
        Put before the suggestion (``"link "``).
    """
    choices = list(choices)
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    if not close:
        low = {c.lower(): c for c in choices}
        close = [low[c] for c in difflib.get_close_matches(word.lower(), list(low), n=1, cutoff=0.6)]
    return f" (did you mean {what}{close[0]!r}?)" if close else ""


def keyword_options(fn: _F) -> _F:
    """Decorator: an unknown keyword argument raises :class:`UnknownOptionError`.

    The check costs nothing on a correct call: the names are only compared when the call
    fails to bind (Python raises ``TypeError`` before the function body runs).
    """
    valid = option_names(fn)
    known = frozenset(option_names(fn, required=True))
    where = fn.__qualname__

    @functools.wraps(fn)
    def checked(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except TypeError:
            for name in kwargs:
                if name not in known:
                    raise unknown_option(where, name, valid) from None
            raise

    return checked  # type: ignore[return-value]  # functools.wraps keeps the signature


def warn(message: str, category: type[Warning]) -> None:
    """``warnings.warn`` with the stack level of the first frame outside offsetik."""
    frame = sys._getframe(1)
    level = 2
    while frame is not None and frame.f_code.co_filename.startswith(_PACKAGE_DIR):
        frame = frame.f_back
        level += 1
    warnings.warn(message, category, stacklevel=level)
