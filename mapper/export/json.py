"""``floorplan.json``: the plan in the floorplan/1 schema (see :meth:`mapper.plan.FloorPlan.to_dict`)."""

from __future__ import annotations

import json
from pathlib import Path

from mapper.plan import FloorPlan


def write_json(plan: FloorPlan, path: str | Path) -> Path:
    path = Path(path)
    path.write_text(json.dumps(plan.to_dict(), indent=1) + "\n")
    return path
