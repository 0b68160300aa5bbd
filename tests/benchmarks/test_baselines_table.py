"""``armgym baselines``: the table reports what evaluating each controller gives."""

from __future__ import annotations

import numpy as np

from armgym.agents.baselines import ForcePositionCT, OperationalSpaceCT
from armgym.agents.cli import main
from armgym.agents.evaluation import evaluate
from armgym.benchmarks.baselines import format_tables, run


def test_rows_are_the_evaluations_of_each_law_and_model_error(tmp_path):
    rows = run(["two_link_planar"], (0.0, 0.3), 8, 0, ("armgym/Reach-v0", "armgym/Contact-v0"), False)
    by = {(r.env, r.law, r.model_error): r.metrics for r in rows}
    assert len(rows) == 2 * (5 + 1)
    out = evaluate(lambda v: OperationalSpaceCT(v, model_error=0.3), "armgym/Reach-v0", {}, 8, 0)
    assert by[("armgym/Reach-v0", "osc_ct", 0.3)]["success"] == np.mean(out["success"])
    out = evaluate(ForcePositionCT, "armgym/Contact-v0", {}, 8, 0)
    assert by[("armgym/Contact-v0", "force_ct", 0.0)]["force_error"] == np.median(out["force_error"])
    assert by[("armgym/Reach-v0", "mpc", 0.0)]["ms_per_step"] > 0  # the planner's compute is reported
    assert "ms_per_step" not in by[("armgym/Reach-v0", "osc_ct", 0.0)]
    text = format_tables(rows)
    assert "**armgym/Reach-v0**" in text and "osc_ct +30% model" in text and "| two_link_planar |" in text
    assert "Compute per control step" in text and "mpc two_link_planar" in text
    md = tmp_path / "b.md"
    argv = ["baselines", "--robots", "two_link_horizontal", "--tasks", "armgym/Track-v0", "--episodes", "2"]
    assert main([*argv, "--out", str(md)]) == 0
    assert "| two_link_horizontal |" in md.read_text()
