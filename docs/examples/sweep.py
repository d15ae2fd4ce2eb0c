"""A sweep with certified cells: the seed's cart-pole design over mass x delay on MuJoCo.

Run: ``python docs/examples/sweep.py`` (about 30 s): each cell is "certified" (inside the
design's certified delay / mass box, and it held), "FAILED" or "not covered".
"""
import tempfile

import tsfuzzy as ts

design = ts.robust_stabilize(ts.get_model("cartpole_5rule"))      # thesis Thm 4.1 on Table 2.1's model
cfg = ts.EpisodeConfig("TSFuzzy/CartPole-v0", x0=[0.3, 0.0], t_final=3.0, extra={"rail": False})
with tempfile.TemporaryDirectory() as out:
    res = ts.sweep(cfg, [ts.DesignSource(design, "thm41")], ["mass=1.0,1.5", "delay=0,0.05,0.12"],
                   out_dir=out, workers=1, progress=False)
d = res["summary"]["designs"]["thm41"]
print("certified at", d["certified_at"])
print("not covered at", d["not_covered_at"])
assert d["counts"]["certificate_failed"] == 0
