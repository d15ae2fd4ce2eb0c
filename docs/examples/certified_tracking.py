"""Certified tracking on MuJoCo in a few lines: the main job's design, a 5 s run, its verdict.

Run: ``python docs/examples/certified_tracking.py`` (about 10 s).
"""
import tsfuzzy as ts
from tsfuzzy.controllers.examples import X_R0_351, design_manipulator_certified

# two-DOF PDC with the model-matching feed-forward, certified under the 25/15 N m torque limits
design = design_manipulator_certified()
print(design.summary())

# the thesis's task (eq. 3.54/3.55) on MuJoCo, starting on the reference, 5 s
cfg = ts.EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1", x0=list(X_R0_351), t_final=5.0)
run = ts.rollout(cfg, ts.DesignSource(design, "certified"), plot=False)
m = run["metrics"]
c = m["certificate"]
err = max(m["error_after_transient_per_state"][i] for i in (0, 2))
print(f"joint-angle error after {m['transient']:g} s: {err:.2g} rad; certificate {c['kind']}: "
      f"applies {c['applies']}, holds {c['holds']} (max V/v = {c['measured']:.3g}); "
      f"saturated steps {m['saturated_steps']}")
assert c["applies"] and c["holds"] and err < 0.01
