# SPDX-License-Identifier: Apache-2.0
"""The base of the project's enumerations.

An :class:`enum.Enum` member is a singleton compared by identity, but ``Enum``
hashes it with a Python-level ``__hash__``. Phases, valve positions and modes key
dictionaries, sets and caches on every control step, where that call was a
measurable part of the offline mission's time (``vbs bench``: offline_rtf).
:class:`IdentityEnum` hashes by identity in C, which agrees with ``Enum``'s
equality.
"""

from __future__ import annotations

from enum import Enum

__all__ = ['IdentityEnum']


class IdentityEnum(Enum):
    """An :class:`~enum.Enum` hashed by identity (members are singletons)."""

    __hash__ = object.__hash__
