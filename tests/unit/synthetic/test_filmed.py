"""Library pedestrians: recorded motion on the generator's drawn bodies, in the generated data."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pedstate.data.sources import JaadSource
from pedstate.motion.library import import_bvh
from pedstate.synthetic import filmed, generate, scene
from pedstate.synthetic.dataset import dataset_key, resolve_params
from pedstate.synthetic.skeleton import Body
from tests.helpers.motion import figure_bvh


def people(n: int, walking: bool, seed: int = 0, step_width: str = "narrow"):
    """n library pedestrians; the bodies are drawn from their own stream, the same for either class."""
    bodies, rng = np.random.default_rng(seed), np.random.default_rng(seed + 1)
    for _ in range(n):
        body = Body.sample(bodies, float(np.clip(bodies.normal(1.70, 0.09), 1.5, 1.95)))
        yield body, filmed.simulate_library_person(rng, 150, 30.0, body, 0.4, walking, step_width=step_width)


@pytest.mark.parametrize("walking", [True, False])
def test_the_body_is_the_drawn_one_not_the_recordings(walking):
    for body, m in people(12, walking):
        c, e = m["coco"], m["extra"]
        spacing = lambda a, b: np.linalg.norm(c[:, a] - c[:, b], axis=1)  # noqa: E731
        np.testing.assert_allclose(spacing(11, 12), body.hip_width, rtol=1e-6)
        np.testing.assert_allclose(spacing(5, 6), body.shoulder_width, rtol=1e-6)
        for (a, b), length in {(11, 13): body.thigh, (14, 16): body.shank, (5, 7): body.upper_arm,
                               (8, 10): body.forearm}.items():
            np.testing.assert_allclose(spacing(a, b), length, rtol=1e-6)
        np.testing.assert_allclose(e[:, 1:5, 2].min(1), 0.0, atol=1e-9)  # a heel or toe on the floor
        assert (m["label"] == int(walking)).all() and m["speed"].mean() > (0.5 if walking else -1)
        if walking:  # along the scene's heading
            d = c[-1, 11:13].mean(0) - c[0, 11:13].mean(0)
            assert np.arctan2(d[1], d[0]) == pytest.approx(0.4, abs=1e-6)
        else:  # stance drawn: feet together to wide
            lat = (c[:, 11] - c[:, 12]) / body.hip_width
            ratio = ((c[:, 15] - c[:, 16]) * lat).sum(1).mean() / body.hip_width
            assert 0.4 < ratio < 1.6


def ankle_spacing_over_hips(body, m) -> float:
    c = m["coco"]
    lat = (c[:, 11] - c[:, 12]) / body.hip_width
    return float(((c[:, 15] - c[:, 16]) * lat).sum(1).mean() / body.hip_width)


def test_walkers_keep_their_recorded_step_width_unless_drawn():
    """Library walkers walk with the recording's narrow step width; with ``step_width="drawn"``
    their feet are spaced as the standers' are (0.45-1.5 x the hips), not by the recording."""
    narrow = [ankle_spacing_over_hips(b, m) for b, m in people(20, True, seed=5)]
    drawn = [ankle_spacing_over_hips(b, m) for b, m in people(20, True, seed=5, step_width="drawn")]
    assert min(narrow) < 0.4 and np.median(narrow) < 0.85  # some closer together than any stander
    assert 0.4 < min(drawn) and max(drawn) < 1.55 and np.median(drawn) > np.median(narrow)


def test_hip_spacing_varies_across_people_and_not_by_class():
    """Every CMU walker is one retargeted figure: filmed, hips and shoulders spread as the drawn
    bodies do, the same for walkers and standers of the same bodies, whatever the recording."""
    rel = {}
    for w in (True, False):
        rows = [[np.linalg.norm(m["coco"][:, a] - m["coco"][:, b], axis=1).mean() / body.height
                 for a, b in ((11, 12), (5, 6))] + [m["source"]] for body, m in people(30, w, seed=3)]
        rel[w] = np.array([r[:2] for r in rows])
        assert len({r[2] for r in rows}) > 5  # many recordings
    assert rel[True][:, 0].std() > 0.008 and rel[True][:, 1].std() > 0.015
    np.testing.assert_allclose(rel[True], rel[False], rtol=1e-6)


def test_library_motion_is_in_the_generated_data_with_labels(tmp_path):
    d = generate(tmp_path, num_videos=3, seed=0, progress=False, library_fraction=1.0)
    p = json.loads((d / "params.json").read_text())
    assert p["library_fraction"] == 1.0 and p["motion_digest"] == filmed.library(None).digest
    tracks = JaadSource(str(d), subsets={"all": ["train", "val", "test"]}, poses=str(d / "poses" / "alphapose")).load()["all"]
    labels = np.concatenate([t.labels for t in tracks])
    assert len(tracks) >= 5 and set(np.unique(labels)) <= {-1, 0, 1} and (labels == 1).any()  # -1: not scored
    assert all(len(np.unique(t.labels[t.labels >= 0])) <= 1 for t in tracks)  # one state per library track
    longest = max(b - a for _, a, b, label in filmed.library(None).runs if label == 1)  # walks: 2.5-5 s
    walks = [len(t.labels) for t in tracks if (t.labels == 1).any()]
    assert walks and max(walks) <= longest / filmed.SLOWEST + 1  # as long as a recorded walk at most


def test_the_procedural_default_keeps_its_key_and_the_share_is_in_it():
    plain = dataset_key(resolve_params(4, 0, {}))
    assert dataset_key(resolve_params(4, 0, {"library_fraction": 0.0})) == plain
    mixed = dataset_key(resolve_params(4, 0, {"library_fraction": 0.5}))
    assert mixed != plain != dataset_key(resolve_params(4, 0, {"library_fraction": 1.0})) != mixed
    with pytest.raises(ValueError, match="library_fraction"):
        resolve_params(4, 0, {"library_fraction": 1.5})


def test_mixed_films_both_kinds_of_pedestrian(monkeypatch):
    calls = []
    real = filmed.simulate_library_person
    monkeypatch.setattr(filmed, "simulate_library_person", lambda *a, **k: calls.append(1) or real(*a, **k))
    p = resolve_params(1, 0, {"library_fraction": 0.5, "pedestrians_per_video": 8})
    tracks = [tr for i in range(4) for tr in scene.simulate_video(np.random.default_rng(i), "v", p, i).tracks]
    assert 0.2 < len(calls) / len(tracks) < 0.8


def test_a_users_library_is_filmed_and_keys_the_dataset(tmp_path):
    (tmp_path / "walk.bvh").write_text(figure_bvh(4.0, 130.0, 25.0))
    (tmp_path / "still.bvh").write_text(figure_bvh(4.0, 0.0, 0.0))
    lib = import_bvh([tmp_path / "walk.bvh", tmp_path / "still.bvh"], tmp_path / "mine")
    d = generate(tmp_path / "gen", num_videos=2, seed=0, progress=False, library_fraction=1.0,
                 motion_library=str(tmp_path / "mine"))
    p = json.loads((d / "params.json").read_text())
    assert p["motion_digest"] == lib.digest != filmed.library(None).digest
    assert p["motion_library"] == str((tmp_path / "mine").resolve())


def test_drawn_step_width_keys_its_own_dataset_and_the_default_keeps_its_key(tmp_path):
    from pedstate.errors import InputError
    from pedstate.synthetic.dataset import dataset_key, resolve_params

    default = resolve_params(4, 0, {})
    assert "step_width" not in default
    assert dataset_key(resolve_params(4, 0, {"step_width": "narrow"})) == dataset_key(default)
    assert dataset_key(resolve_params(4, 0, {"step_width": "drawn"})) != dataset_key(default)
    with pytest.raises(InputError, match="step_width must be one of"):
        resolve_params(4, 0, {"step_width": "wide"})


def test_parked_cars_film_their_share_of_the_videos_and_leave_the_others_as_they_were():
    from pedstate.errors import InputError

    default = resolve_params(1, 0, {})
    assert "parked_fraction" not in default
    assert dataset_key(resolve_params(1, 0, {"parked_fraction": 0.0})) == dataset_key(default)
    half = resolve_params(1, 0, {"parked_fraction": 0.5})
    assert dataset_key(half) != dataset_key(default)
    for bad in (-0.1, 1.5):
        with pytest.raises(InputError, match="parked_fraction must be in"):
            resolve_params(1, 0, {"parked_fraction": bad})
    parked = []
    for i in range(8):
        moving = scene.simulate_video(np.random.default_rng(i), "v", default, i)
        video = scene.simulate_video(np.random.default_rng(i), "v", half, i)
        assert video.n_frames == moving.n_frames and len(video.tracks) == len(moving.tracks)
        if set(video.vehicle) == {"stopped"}:
            parked.append(i)
        else:  # the moving twin, frame for frame
            assert video.vehicle == moving.vehicle
            assert all(np.array_equal(a.det["keypoints"], b.det["keypoints"])
                       for a, b in zip(video.tracks, moving.tracks))
    assert 3 <= len(parked) <= 5  # spread evenly over the videos (a Weyl sequence), not drawn
    assert any(set(scene.simulate_video(np.random.default_rng(i), "v", default, i).vehicle) != {"stopped"}
               for i in parked)


def test_noise_scale_reaches_the_detector_and_keys_its_own_dataset(tmp_path, monkeypatch):
    """``data.noise_scale`` multiplies every track's drawn localisation error; 1 is the default
    data, key included, and a scale that is not a positive number is refused."""
    from pedstate.data import SyntheticSource
    from pedstate.errors import InputError
    from pedstate.synthetic import detector

    default = resolve_params(1, 0, {})
    assert dataset_key(resolve_params(1, 0, {"noise_scale": 1})) == dataset_key(default)
    noisy = resolve_params(1, 0, {"noise_scale": 1.5})
    assert dataset_key(noisy) != dataset_key(default)
    for bad in (0, -1.0, float("nan"), float("inf"), "loud", None):
        with pytest.raises(InputError, match="noise_scale must be a positive number"):
            resolve_params(1, 0, {"noise_scale": bad})
    assert SyntheticSource(str(tmp_path), noise_scale=1.0)._params() == {}
    assert SyntheticSource(str(tmp_path), noise_scale=None)._params() == {}  # data.noise_scale=null: the default
    assert SyntheticSource(str(tmp_path), noise_scale=1.5)._params() == {"noise_scale": 1.5}

    drawn = []
    quality = detector.sample_quality
    monkeypatch.setattr(detector, "sample_quality", lambda rng, s: drawn.append(s) or quality(rng, s))
    scene.simulate_video(np.random.default_rng(0), "v", noisy, 0)
    assert drawn and set(drawn) == {1.5}
    q1, q2 = quality(np.random.default_rng(3), 1.0), quality(np.random.default_rng(3), 1.5)
    for k in ("sigma_rel", "sigma_abs"):
        assert q2[k] == pytest.approx(1.5 * q1[k])
