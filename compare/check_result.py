"""The result of a model check (:func:`compare.check_api.check`), SciPy ``OptimizeResult``
style: ``success``, ``status``, ``message``, ``params``, ``achieved`` and ``to_dict()`` (the
check.json record); every output file is written from it (``compare.check_api.write_outputs``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from hertz_head_drop.compare.check_grade import GRADED


@dataclass
class CheckResult:
    """A model check (SciPy ``OptimizeResult`` style): ``record`` is check.json (also readable
    as ``result["passed"]``), ``rows`` check.csv, ``fits`` the force-law fits, ``runs`` the
    stages' traces the figures are drawn from, ``falls`` the own falls (``FallResult``),
    ``protocol`` the certification protocol's grading (``compare.protocols.check_protocol``)."""

    record: dict
    out: Path
    rows: pd.DataFrame = field(default_factory=pd.DataFrame)
    fits: pd.DataFrame = field(default_factory=pd.DataFrame)
    runs: dict = field(default_factory=dict)
    head_name: str = ""
    falls: list = field(default_factory=list)
    protocol: dict | None = None
    protocol_only: bool = False

    @property
    def success(self) -> bool:
        """Every graded metric of the verdict's stages passes (and every graded protocol rule)."""
        ok = self.record["passed"]
        return bool(ok and (self.protocol is None or self.protocol["passed"]))

    @property
    def status(self) -> str:
        return "PASS" if self.success else "FAIL"

    @property
    def message(self) -> str:
        """The verdict, naming the protocol's rules that were not graded."""
        if self.protocol is None:
            return self.status
        from hertz_head_drop.compare import protocols
        return protocols.verdict_word(self.protocol, self.success)

    @property
    def params(self) -> dict:
        """What was checked and how: model, engine, head, subject, surface, heights, timestep, tolerances."""
        keys = ("model", "engine", "selector", "head", "subject", "surface", "heights_m", "timestep_s", "tolerance_pct")
        src = self.record if not self.protocol_only else self.protocol
        return {k: src[k] for k in keys if k in src} | ({"protocol": self.protocol["protocol"]} if self.protocol else {})

    @property
    def achieved(self) -> list[dict]:
        """The graded numbers: per stage, height and metric the model's value, the reference's, the
        departure (%) and pass; per protocol height and rule its measured value and pass."""
        out = []
        if len(self.rows):
            d = self.rows[self.rows.metric.isin(GRADED)]
            out += d[["stage", "height_m", "metric", "model", "hertz", "departure_pct", "pass"]].to_dict("records")
        for g in (self.protocol or {}).get("per_height", []):
            out += [{"stage": "protocol", "height_m": g["height_m"], "metric": r["rule"], "model": r["measured"],
                     "pass": r["pass"]} for r in g["rules"]]
        return out

    def to_dict(self) -> dict:
        """check.json's content."""
        return dict(self.record)

    def __getitem__(self, key):
        return self.record[key]

    def __contains__(self, key) -> bool:
        return key in self.record

    def get(self, key, default=None):
        return self.record.get(key, default)
