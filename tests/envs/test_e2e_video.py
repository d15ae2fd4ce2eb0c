"""Off-screen video: the MP4 decodes, has the expected frame count and size, frames change,
and recording does not change the trajectory."""
from __future__ import annotations

import imageio.v2 as iio
import numpy as np
import pytest

from tsfuzzy.controllers.evaluation import load_source
from tsfuzzy.envs.config import EpisodeConfig
from tsfuzzy.envs.testbed import rollout

CFG = dict(env_id="TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1", t_final=2.0, mass_scale={"link2": 1.05})


def _frames(path):
    r = iio.get_reader(str(path))
    meta = r.get_meta_data()
    frames = [f for f in r]
    r.close()
    return meta, frames


def test_video_decodes_with_expected_frames_size_and_motion(tmp_path, gc_design):
    """2 s at 20 fps in real time -> floor(2 * 20) + 1 = 41 frames of 320x240; H.264."""
    cfg = EpisodeConfig(**CFG)
    path = tmp_path / "run.mp4"
    res = rollout(cfg, load_source(gc_design), video=path, fps=20, width=320, height=240)
    assert res["video"]["frames"] == 41
    meta, frames = _frames(path)
    assert meta["codec"] == "h264" and meta["fps"] == pytest.approx(20.0)
    assert len(frames) == 41
    assert all(f.shape == (240, 320, 3) and f.dtype == np.uint8 for f in frames)
    body = [f[40:].astype(float) for f in frames]          # below the text band
    diffs = [np.abs(body[i + 1] - body[i]).mean() for i in range(len(body) - 1)]
    assert np.abs(body[-1] - body[0]).mean() > 1.0          # the arm moved
    assert sum(d > 0.05 for d in diffs[:10]) >= 8           # and it moves from frame to frame early on
    band = frames[0][:30].astype(float)                      # the overlay: white text on a dark band
    assert band.mean() < frames[0][100:].astype(float).mean() and band.max() > 200
    assert not list(tmp_path.glob(".*partial*"))


def test_recording_leaves_the_trajectory_unchanged_and_speed_sets_the_frame_count(tmp_path, gc_design):
    cfg = EpisodeConfig(**CFG)
    plain = rollout(cfg, load_source(gc_design))["traj"]
    rec = rollout(cfg, load_source(gc_design), video=tmp_path / "fast.mp4", fps=10, speed=2.0, width=160, height=160)
    for k in ("t", "x", "x_r", "u", "u_cmd"):
        np.testing.assert_array_equal(plain[k], rec["traj"][k])
    assert rec["video"]["frames"] == 11                      # 2 s at 2x speed, 10 fps: 1 s of video
    assert len(_frames(tmp_path / "fast.mp4")[1]) == 11


def test_video_bad_input_writes_nothing(tmp_path, gc_design):
    cfg = EpisodeConfig(**CFG)
    with pytest.raises(ValueError, match="even frame sizes"):
        rollout(cfg, load_source(gc_design), video=tmp_path / "odd.mp4", width=161, height=160)
    with pytest.raises(ValueError, match="no renderer"):     # an ODE plant
        rollout(EpisodeConfig("TSFuzzy/Lee4-v0", t_final=0.1), load_source("zero"), video=tmp_path / "x.mp4")
    with pytest.raises(ValueError, match=".mp4"):
        rollout(cfg, load_source(gc_design), video=tmp_path / "x.avi")
    assert list(tmp_path.iterdir()) == []
