# SPDX-License-Identifier: Apache-2.0
"""What is missing from a bag: damaged regions, missing messages and lockstep steps.

The reader never skips anything silently: it reads every intact record and
describes the rest in a :class:`BagDamage`, which every reading function raises
as :class:`BagDamaged` unless the caller allows damage. ``vbs analyze`` and
``vbs replay`` exit with :data:`DAMAGED_EXIT_CODE` on a damaged bag unless given
``--allow-damaged``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Any

from vbs_ros.errors import BagError

__all__ = ['DamageKind', 'DamagedRegion', 'BagDamage', 'BagDamaged', 'step_gaps', 'missing_counts',
           'DAMAGED_EXIT_CODE']

#: Exit code of ``vbs analyze`` and ``vbs replay`` for a damaged bag (2 is bad input).
DAMAGED_EXIT_CODE = 3


def _seconds(ns: int | None) -> float | None:
    return None if ns is None else ns * 1e-9


class DamageKind(Enum):
    """What is wrong with a region of a storage file; the value says it in words."""

    UNREADABLE = 'unreadable records'
    CUT_OFF = 'cut off: the file ends inside a record'
    UNFINISHED = 'end: the writer stopped here'
    NOT_DECOMPRESSIBLE = 'chunk cannot be decompressed'
    CHECKSUM = 'chunk checksum mismatch: its messages may be wrong'
    DATABASE = 'unreadable database pages'


@dataclass(frozen=True)
class DamagedRegion:
    """A part of a storage file that could not be read (or, by its checksum, is wrong).

    Attributes
    ----------
    file : str
        The storage file, relative to the bag folder.
    byte_start, byte_end : int
        The unreadable bytes of the file, ``[byte_start, byte_end)``.
    t_start_ns, t_end_ns : int or None
        Bag time (ns) between which the lost messages were recorded, where known.
    messages : int or None
        Messages lost in it, where an index says how many.
    kind : DamageKind
        What is wrong.
    """

    file: str
    byte_start: int
    byte_end: int
    t_start_ns: int | None
    t_end_ns: int | None
    messages: int | None
    kind: DamageKind

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready, times in seconds of bag time."""
        return {'file': self.file, 'bytes': [self.byte_start, self.byte_end],
                't_start_s': _seconds(self.t_start_ns), 't_end_s': _seconds(self.t_end_ns),
                'messages_missing': self.messages, 'what': self.kind.value}

    def when(self) -> str:
        """The time range in words ('t 25.3..32.7 s', 'after t 12 s')."""
        start, end = _seconds(self.t_start_ns), _seconds(self.t_end_ns)
        if start is not None and end is not None:
            return f't {start:.6g}..{end:.6g} s'
        if start is not None:
            return f'after t {start:.6g} s'
        if end is not None:
            return f'before t {end:.6g} s'
        return 'at an unknown time'


def step_gaps(steps: Iterable[int]) -> tuple[tuple[int, int], ...]:
    """The runs of steps missing between the first and the last of ``steps``.

    >>> step_gaps([0, 1, 2, 5, 6, 9])
    ((3, 4), (7, 8))
    """
    present = sorted(set(steps))
    return tuple((a + 1, b - 1) for a, b in zip(present, present[1:]) if b - a > 1)


@dataclass(frozen=True)
class BagDamage:
    """Everything a reader knows to be missing from a bag.

    Attributes
    ----------
    closed : bool
        Whether the writer closed the bag (an MCAP footer; the sqlite3 metadata row).
    regions : tuple of DamagedRegion
        The parts of the storage that could not be read.
    missing : Mapping[str, int]
        Messages per topic the bag's own counts (MCAP statistics, else metadata.yaml)
        promise but the storage does not hold.
    counts_known : bool
        Whether those counts are the bag's final ones; when False (a bag not closed,
        a provisional metadata.yaml, or none) ``missing`` is a lower bound.
    steps : tuple of (int, int)
        Runs of lockstep steps (``step`` of ``/vbs/state``) missing, first and last.
    undecodable : int
        Messages whose bytes were read but are not a message of their type.
    notes : tuple of str
        What the reader had to work around without data being lost.
    """

    closed: bool = True
    regions: tuple[DamagedRegion, ...] = ()
    missing: Mapping[str, int] = field(default_factory=dict)
    counts_known: bool = True
    steps: tuple[tuple[int, int], ...] = ()
    undecodable: int = 0
    notes: tuple[str, ...] = ()

    @property
    def damaged(self) -> bool:
        """Whether anything is, or may be, missing."""
        return (not self.closed or bool(self.regions) or self.messages_missing > 0
                or bool(self.steps) or self.undecodable > 0)

    @property
    def messages_missing(self) -> int:
        """Messages known to be missing (a lower bound unless ``counts_known``)."""
        return sum(self.missing.values())

    @property
    def steps_missing(self) -> int:
        """Lockstep steps missing between the first and last step in the bag."""
        return sum(b - a + 1 for a, b in self.steps)

    def with_steps(self, steps: Iterable[int], undecodable: int = 0) -> BagDamage:
        """The damage with the gaps in the lockstep ``steps`` the bag holds.

        ``undecodable``: messages found that could not be decoded.
        """
        return replace(self, steps=step_gaps(steps), undecodable=undecodable)

    def summary(self) -> str:
        """One line: what is missing, and where."""
        parts = []
        ends = [r for r in self.regions if r.kind in (DamageKind.UNFINISHED, DamageKind.CUT_OFF)]
        if not self.closed:
            stopped = f'it stopped {ends[0].when()}; ' if ends else ''
            parts.append(f'not closed by its writer ({stopped}what came after its last '
                         'checkpoint is missing)')
        if self.messages_missing:
            bound = '' if self.counts_known else 'at least '
            parts.append(f'{bound}{self.messages_missing} messages missing')
        if self.undecodable:
            parts.append(f'{self.undecodable} messages cannot be decoded')
        if self.steps:
            plural = 's' if self.steps_missing > 1 else ''
            parts.append(f'{self.steps_missing} lockstep step{plural} missing (' + ', '.join(
                f'{a}' if a == b else f'{a}..{b}' for a, b in self.steps[:3])
                + (', ...' if len(self.steps) > 3 else '') + ')')
        shown = [r for r in self.regions if r.kind != DamageKind.UNFINISHED]
        if shown:
            parts.append(f'{len(shown)} damaged region{"s" if len(shown) > 1 else ""} ('
                         + ', '.join(f'{r.kind.value} {r.when()}' for r in shown[:3])
                         + (', ...' if len(shown) > 3 else '') + ')')
        return '; '.join(parts) if parts else 'intact'

    def as_dict(self) -> dict[str, Any]:
        """The ``damage`` object of the JSON output."""
        return {'damaged': self.damaged, 'closed': self.closed,
                'messages_missing': self.messages_missing,
                'messages_missing_is_lower_bound': not self.counts_known,
                'missing_by_topic': {t: n for t, n in self.missing.items() if n},
                'messages_undecodable': self.undecodable,
                'steps_missing': self.steps_missing,
                'step_gaps': [list(gap) for gap in self.steps],
                'regions': [r.as_dict() for r in self.regions],
                'notes': list(self.notes)}


class BagDamaged(BagError):
    """A bag is damaged or unfinished and the caller did not allow reading it so."""

    def __init__(self, path: object, damage: BagDamage) -> None:
        self.damage = damage
        super().__init__(f'{path}: damaged: {damage.summary()}')


def missing_counts(expected: Mapping[str, int], read: Mapping[str, int]) -> dict[str, int]:
    """Per topic, how many of ``expected`` messages were not ``read``."""
    return {topic: count - read.get(topic, 0) for topic, count in expected.items()
            if count > read.get(topic, 0)}
