"""What a run warned of: each text once, at most MAX_KEPT of them, and episodes summarised.

Warnings arrive as "instance 'NAME': text" (the master's form). Most are kept and shown as they
come. Episodes are the exception: a model that reports a condition which comes and goes (a cable
in compression) says so once when it begins and once when it ends, in these two forms:
    "<Model>: <subject> in <condition> (<quantity> <value> <unit>) at t = <t> s; <advice>"
    "<Model>: <subject> was in <condition> from t = <t0> s to <t1> s, worst <quantity> <value> <unit>"
Those are kept apart, every one of them (they are bounded by the number of steps), and each
(instance, subject, condition) becomes one line at the end: how many episodes, from when to when,
and the worst value; `verbose` also shows each message as it comes. An episode still open when the
run ends counts with the value it began with (its worst is not known).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

MAX_KEPT = 100
_NUMBER = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?|[-+]?inf|nan"   # as Python's float() writes them
_FROM = re.compile(r"^instance '(?P<instance>[^']+)': (?P<text>.*)$", re.S)
_BEGINS = re.compile(rf"^(?P<model>[^:]+): (?P<subject>.+?) in (?P<condition>[^()]+?) \((?P<quantity>\w+) "
                     rf"(?P<value>{_NUMBER}) (?P<unit>[^)\s]+)\) at t = (?P<t>{_NUMBER}) s(?:; (?P<advice>.*))?$", re.S)
_ENDS = re.compile(rf"^(?P<model>[^:]+): (?P<subject>.+?) was in (?P<condition>.+?) from t = (?P<t0>{_NUMBER}) s to "
                   rf"(?P<t1>{_NUMBER}) s, worst (?P<quantity>\w+) (?P<value>{_NUMBER}) (?P<unit>\S+)$", re.S)


@dataclass
class Episodes:
    """Every episode of one (instance, subject, condition), in the order they began."""
    instance: str
    model: str
    subject: str
    condition: str
    quantity: str
    unit: str
    advice: str = ""
    spans: list = field(default_factory=list)  # [start, end or None, worst or the value it began with]

    def line(self) -> str:
        first, last = self.spans[0], self.spans[-1]
        count = "once" if len(self.spans) == 1 else f"{len(self.spans)} times"
        until = "the end of the run" if last[1] is None else f"{last[1]:g} s"
        worst = min((s[2] for s in self.spans), key=lambda x: -abs(x))
        beyond = f" (or beyond: still in {self.condition} at the end)" if last[1] is None else ""
        text = (f"instance '{self.instance}': {self.model}: {self.subject} in {self.condition} {count} from "
                f"t = {first[0]:g} s to {until}, worst {self.quantity} {worst:g} {self.unit}{beyond}")
        return text + (f"; {self.advice}" if self.advice else "")

    def records(self) -> list[dict]:
        return [{"instance": self.instance, "subject": self.subject, "condition": self.condition,
                 "start": start, "end": end, "worst": worst, "quantity": self.quantity, "unit": self.unit}
                for start, end, worst in self.spans]


class WarningLog:
    def __init__(self, show=None, verbose: bool = False):
        """show(text): what the user sees, as it comes; verbose: every episode message too."""
        self.show, self.verbose = show, verbose
        self.kept: list[str] = []
        self.more = 0
        self._seen: set[str] = set()
        self.episodes: dict[tuple, Episodes] = {}

    def take(self, message: str) -> None:
        if message in self._seen:
            return
        if self._episode(message):
            if self.verbose and self.show is not None:
                self.show(message)
            return
        if len(self.kept) >= MAX_KEPT:
            self.more += 1
            return
        self._seen.add(message)
        self.kept.append(message)
        if self.show is not None:
            self.show(message)

    def _episode(self, message: str) -> bool:
        m = _FROM.match(message)
        e = m and (_BEGINS.match(m["text"]) or _ENDS.match(m["text"]))
        if not e:
            return False
        key = (m["instance"], e["model"], e["subject"], e["condition"])
        group = self.episodes.setdefault(key, Episodes(m["instance"], e["model"], e["subject"], e["condition"],
                                                       e["quantity"], e["unit"]))
        value, last = float(e["value"]), group.spans[-1] if group.spans else None
        if e.re is _BEGINS:
            group.advice = group.advice or (e["advice"] or "")
            if not (last and last[1] is None and last[0] == float(e["t"])):  # said twice: counted once
                group.spans.append([float(e["t"]), None, value])
        else:  # the end of the episode that began at t0 (the last one, unless a begin went unseen)
            start = float(e["t0"])
            span = last if last and last[1] is None else None
            if span is None or span[0] != start:
                group.spans.append(span := [start, None, value])
            span[1], span[2] = float(e["t1"]), value
        return True

    def closing_lines(self) -> list[str]:
        """One line per episode group, then how many warnings were not kept."""
        return [g.line() for g in self.episodes.values()] + ([f"... and {self.more} more warnings"] if self.more
                                                             else [])

    def finish(self) -> None:
        """Show the closing lines (once the run is over)."""
        for line in self.closing_lines() if self.show is not None else ():
            self.show(line)

    def summary(self) -> dict:
        """For summary.json: the warnings as shown (kept, then the closing lines) and every episode."""
        return {"warnings": self.kept + self.closing_lines(),
                "episodes": sorted((r for g in self.episodes.values() for r in g.records()), key=lambda r: r["start"])}
