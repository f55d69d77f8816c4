"""critter.learn and the model: the paper's results through Python, the same models as the
command line, errors, threads and interruption."""

import json
import subprocess
import threading

import numpy as np
import pytest

import critter

E = 10 / 11


def ring_neighbours_exact(positions):
    """Whether every sonar's two nearest in the layout are its ring neighbours."""
    n = len(positions)
    d = np.linalg.norm(positions[:, None, :] - positions[None, :, :], axis=2)
    np.fill_diagonal(d, np.inf)
    for i in range(n):
        nearest = set(np.argsort(d[i])[:2])
        if nearest != {(i - 1) % n, (i + 1) % n}:
            return False
    return True


def test_the_papers_results(critter_model):
    m = critter_model
    assert m.groups == [[0], list(range(1, 17)), [17], [18], [19], [20]]
    assert len(m.sensoria) == 1
    s = m.sensoria[0]
    assert s.sensors.dtype == np.int64 and list(s.sensors) == list(range(1, 17))
    assert s.positions.shape == (16, 2)
    assert ring_neighbours_exact(s.positions)
    assert s.neighbours_chosen_by in ("d1", "scaled") and s.kept_nearest == 16
    assert s.motion_levels == 1  # a turn moves the ring by at most one sonar
    assert m.parameters["local_scale"] is True and m.parameters["levels"] == 0
    stages = dict(m.timings)
    for stage, part, seconds in m.timing_parts:
        assert part == "waiting for the history" and 0 <= seconds <= stages[stage]
    assert [stage for stage, _, _ in m.timing_parts] == ["pass 1", "pass 2"]
    # A history in memory: pass 1's pair-steps, 210 a step over one pass, and its steps of
    # statistics; pass 2's motion fields of every step, and no spill.
    assert m.timing_amounts == [("pass 1", "pair-steps", 210.0 * m.steps),
                                ("pass 1", "steps of statistics", float(m.steps)),
                                ("pass 2", "steps", float(m.steps))]
    a = s.action_space
    assert a.dof == 2
    assert a.components[0].variance_fraction > a.components[1].variance_fraction
    assert a.components[0].field.shape == (16, 2)
    pc1 = sorted(tuple(np.round(p.action, 6)) for p in a.primitives if p.component == 0)
    pc2 = sorted(tuple(np.round(p.action, 6)) for p in a.primitives if p.component == 1)
    assert pc1 == [(round(-E, 6), round(-E, 6)), (round(E, 6), round(-E, 6))]
    assert pc2 == [(0.0, round(E, 6))]
    assert m.distance["d1"].shape == (21, 21)
    assert m.parameters["bins"] == 100 and m.parameters["threshold"] is None
    d = critter.diagnose(m, world="critter")
    for p in d.primitives:
        if p.component == 0:
            assert p.verdict == "turn"
            assert p.period == pytest.approx(360 / (22.5 * E), rel=0.02)
        else:
            assert p.verdict == "travel"
    assert json.loads(d.to_json())["format"] == "critter-diagnosis"


def test_arrays_learn_like_a_history(critter_history, critter_model):
    h = critter_history
    m = critter.learn(h.senses, h.actions)
    assert m.groups == critter_model.groups
    assert m.sense_names[:2] == ["s_0", "s_1"]
    assert m.sensoria[0].action_space.dof == 2


def test_shuffled_columns_give_the_groups_shuffled(critter_history, critter_model):
    rng = np.random.default_rng(5)
    perm = rng.permutation(21)
    h = critter_history
    shuffled = critter.learn(critter.History(h.senses[:, perm], h.actions))
    mapped = sorted(sorted(int(perm[k]) for k in g) for g in shuffled.groups)
    assert mapped == sorted(critter_model.groups)


def test_the_same_model_json_as_the_command_line(tmp_path, cli, critter_history):
    critter.write_history(critter_history, tmp_path / "h.csv")
    subprocess.run([cli, "learn", str(tmp_path / "h.csv"), "-o", str(tmp_path / "cli"), "-q",
                    "--bins", "80"], check=True, capture_output=True)
    ours = critter.learn(critter.read_history(tmp_path / "h.csv"), bins=80)
    assert ours.to_json() == (tmp_path / "cli" / "model.json").read_text()


def test_episodes_from_arrays_from_files_and_from_simulate(tmp_path):
    h = critter.simulate("critter", steps=4000, seed=6, episodes=2)
    assert h.episodes is not None and h.episodes.dtype == np.int64
    assert list(np.bincount(h.episodes)) == [2000, 2000]
    again = critter.History(h.senses, h.actions, h.sense_names, h.action_names,
                            episodes=h.episodes * 10 + 3)
    one = critter.learn(h).to_json()
    assert critter.learn(again).to_json() == one
    assert json.loads(one)["episodes"] == 2
    assert critter.learn(h.senses, h.actions).to_json() != one
    # The two runs as files of their own: one history, the same model.
    first = critter.History(h.senses[:2000], h.actions[:2000], h.sense_names, h.action_names)
    second = critter.History(h.senses[2000:], h.actions[2000:], h.sense_names, h.action_names)
    critter.write_history(first, tmp_path / "a.csv")
    critter.write_history(second, tmp_path / "b_npy")
    assert critter.learn([tmp_path / "a.csv", str(tmp_path / "b_npy")]).to_json() == one
    critter.write_history(h, tmp_path / "h.csv")
    assert critter.read_history(tmp_path / "h.csv").episodes.tolist() == h.episodes.tolist()
    assert critter.learn(tmp_path / "h.csv").to_json() == one
    with pytest.raises(ValueError, match="episodes must be 4000 integer labels"):
        critter.History(h.senses, h.actions, episodes=h.episodes[:10])


def test_save_and_load_give_the_same_model(tmp_path, critter_history, critter_model):
    critter_model.save(tmp_path / "out", history=critter_history)
    for name in ["model.json", "report.html", "formation_0.svg", "amvf_0.svg"]:
        assert (tmp_path / "out" / name).exists(), name
    assert "adjusted Rand index" in (tmp_path / "out" / "report.html").read_text()
    assert critter.load_model(tmp_path / "out" / "model.json") == critter_model
    with pytest.raises(ValueError, match="is not a critter model"):
        (tmp_path / "x.json").write_text('{"format": "other"}')
        critter.load_model(tmp_path / "x.json")


def test_large_arrays_are_saved_as_npy_files_beside_model_json(tmp_path):
    # 360 beams: n x n = 129 600 distances each, more than model.json holds inline.
    h = critter.simulate("laser", steps=600, beams=360, seed=2)
    m = critter.learn(h)
    m.save(tmp_path / "m")
    j = json.loads((tmp_path / "m" / "model.json").read_text())
    assert j["version"] == 2
    assert j["distance"]["d1"] == {"npy": "d1.npy", "shape": [360, 360], "dtype": "<f4"}
    d1 = np.load(tmp_path / "m" / "d1.npy")
    assert d1.dtype == np.float32 and d1.shape == (360, 360)
    assert np.array_equal(d1, m.distance["d1"].astype(np.float32))
    back = critter.load_model(tmp_path / "m" / "model.json")
    assert np.array_equal(back.distance["d1"], d1.astype(np.float64))
    assert back.groups == m.groups and back.mcrt == m.mcrt


def test_every_error_class(critter_history):
    h = critter_history
    senses = h.senses[:200].copy()
    senses[7, 3] = np.nan
    with pytest.raises(ValueError, match=r"row 7, column 3 \('s_3'\): the sense is nan"):
        critter.learn(senses, h.actions[:200])
    actions = h.actions[:200].copy()
    actions[12, 1] = 1.5
    with pytest.raises(ValueError, match=r"row 12, column 1 \('a_1'\): action 'a_1' is 1.5"):
        critter.learn(h.senses[:200], actions)
    senses[7, 3] = np.inf
    with pytest.raises(ValueError, match="the sense is inf"):
        critter.learn(senses, h.actions[:200])
    with pytest.raises(ValueError, match="senses have 200 steps but actions have 100"):
        critter.learn(h.senses[:200], h.actions[:100])
    with pytest.raises(TypeError, match="unexpected keyword argument 'binz'"):
        critter.learn(h, binz=10)
    with pytest.raises(ValueError, match=r"option bins takes an integer from 1 to 10000, got '-5'"):
        critter.learn(h, bins=-5)
    with pytest.raises(ValueError, match="normalize 'loud' is not one of: auto, none, minmax"):
        critter.learn(h, normalize="loud")
    with pytest.raises(ValueError, match="the history holds a single step"):
        critter.learn(h.senses[:1], h.actions[:1])
    with pytest.raises(TypeError, match="unexpected keyword argument 'retina'"):
        critter.learn(h, retina=4)
    with pytest.raises(ValueError, match="unknown world 'boat'"):
        critter.simulate("boat")


def test_keywords_are_the_command_lines(critter_history, critter_model):
    doc = critter.learn.__doc__
    for name in ["bins=100", "threshold=None", "normalize=auto", "radius=0.3", "threads=0",
                 "min_primitive_fraction=0.25", "spatial_gradient=average",
                 "local_scale=true"]:
        assert name in doc, name
    m = critter.learn(critter_history, threshold=0.6, threads=1, smooth=False, min_group=10)
    assert m.threshold == 0.6 and m.threshold_reason == "given"
    assert m.parameters["smooth"] is False
    plain = critter.learn(critter_history, local_scale=False)
    assert plain.parameters["local_scale"] is False
    assert plain.sensoria[0].neighbours_chosen_by == "d1"
    # The thread count changes nothing.
    assert critter.learn(critter_history, threads=1).to_json() == critter_model.to_json()


def test_two_threads_learn_at_once_as_one_after_the_other(critter_history):
    eye = critter.simulate("eye", steps=20000, seed=2)
    alone = [critter.learn(critter_history, threads=1), critter.learn(eye, threads=1)]
    together = [None, None]

    def run(k, h):
        together[k] = critter.learn(h, threads=1)

    workers = [threading.Thread(target=run, args=(0, critter_history)),
               threading.Thread(target=run, args=(1, eye))]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    assert together[0] == alone[0]
    assert together[1] == alone[1]


def test_progress_is_reported_and_an_exception_in_it_ends_learning(critter_history):
    seen = []
    critter.learn(critter_history, progress=lambda stage, done, total: seen.append((stage, done)))
    assert ("pass 1", 20000) in seen
    assert any(stage == "pass 2" for stage, _ in seen)

    def interrupt(stage, done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        critter.learn(critter_history, progress=interrupt)
    # The module is still usable afterwards.
    assert critter.learn(critter_history).groups[1] == list(range(1, 17))


def test_world_keywords_reach_simulate_and_diagnose(critter_model):
    tank = critter.simulate("tank", steps=500, sonar_range=30)
    assert tank.truth["parameters"]["sonar_range"] == 30
    assert tank.truth["parameters"]["motor"] == "tank"
    d = critter.diagnose(critter_model, world="critter", starts=3, max_turn_deg=11.25)
    turns = [p for p in d.primitives if p.verdict == "turn"]
    assert turns and all(p.period == pytest.approx(360 / (11.25 * E), rel=0.02) for p in turns)
    with pytest.raises(ValueError, match="option retina takes an integer from 2 to 64"):
        critter.simulate("eye", steps=10, retina=1)
    with pytest.raises(ValueError, match="the model has 2 action components but world 'eye' takes 3"):
        critter.diagnose(critter_model, world="eye")


def test_real_logs_import(shared_data):
    duke = critter.import_dpslam(shared_data / "duke_loop5.log")
    assert duke.senses.shape == (551, 181)
    assert duke.metadata["log_format"] == "dpslam"
    m = critter.learn(duke)
    assert len(m.sensoria) == 1 and len(m.sensoria[0].sensors) == 181
    intel = critter.import_carmen(shared_data / "intel-corrected.log.gz")
    assert intel.senses.shape == (910, 180)
    assert intel.metadata["log_format"] == "carmen"


def test_dead_senses_sentinels_and_box_ranges(tmp_path):
    # A laser whose no-return reads 0, with masked beams (a list of indices, or text).
    h = critter.simulate(
        "laser", steps=3000, policy="forward", beams=30, max_range=20, sentinel="zero",
        masked=2, masked_beams=[15],
    )
    assert h.truth["parameters"]["masked"] == [0, 15, 29]
    assert critter.simulate("laser", steps=10, beams=30, masked_beams="3,7-8").truth[
        "parameters"]["masked"] == [3, 7, 8]
    m = critter.learn(h)
    assert m.dead == [0, 15, 29]
    assert all(15 not in g for g in m.groups)
    assert len(m.normalization) == 30
    live = m.normalization[5]
    assert live.kind == "robust" and live.sentinel == 0.0 and live.is_sentinel(0.0)
    assert 0 < live.sentinel_share < 1 and live.low < live.high < 20
    assert m.normalization[15].sentinel is None and m.normalization[15].low == 0.0
    assert m.parameters["sentinel_mode"] == "saturate" and m.parameters["fence"] == 1.5
    missing = critter.learn(h, sentinel_mode="missing")
    assert missing.parameters["sentinel_mode"] == "missing"
    with pytest.raises(ValueError, match="sentinel_mode 'never' is not one of: saturate, missing"):
        critter.learn(h, sentinel_mode="never")
    # Actions that never reach the last boxes: the boxes span what the robot did.
    slow = critter.simulate("critter", steps=4000, seed=6)
    small = critter.learn(slow.senses, 0.4 * slow.actions)
    assert len(small.box_ranges) == 2 and small.box_ranges[0] < 0.5
    assert list(small.sensoria[0].action_space.box_range) == small.box_ranges
    assert critter.learn(slow.senses, 0.4 * slow.actions, box_range="full").box_ranges == []
    # Boxes: the paper's 11 for these (they fill part of the boxes), 7 for 2 000 steps of
    # uniform actions, and as given.
    assert small.boxes_per_component == 11
    assert critter.learn(slow.senses[:2000], slow.actions[:2000]).boxes_per_component == 7
    assert critter.learn(slow.senses[:2000], slow.actions[:2000],
                         boxes_per_component=11).boxes_per_component == 11
    # The model round-trips.
    m.save(tmp_path / "laser")
    back = critter.load_model(tmp_path / "laser" / "model.json")
    assert back == m and back.dead == m.dead


def test_a_ring_with_dead_sonars_keeps_its_gaps():
    # Sonars 1, 8 and 14 read one value in numpy arrays: the 13 left are one group, laid out
    # over d1's tour as a ring with three gaps; ring=False gives the chain of before.
    h = critter.simulate("critter", steps=20000, seed=1)
    senses = h.senses.copy()
    for sonar in (1, 8, 14):
        senses[:, 1 + sonar] = 1.0
    live = [1 + k for k in range(16) if k not in (1, 8, 14)]
    angle = np.radians(22.5 * (np.array(live) - 1))
    truth = np.stack([np.cos(angle), np.sin(angle)], axis=1)

    def rank_agreement(positions):
        i, j = np.triu_indices(len(live), 1)
        learned = np.linalg.norm(positions[i] - positions[j], axis=1)
        true = np.linalg.norm(truth[i] - truth[j], axis=1)
        rank = lambda v: np.argsort(np.argsort(v, kind="stable"), kind="stable")
        return np.corrcoef(rank(learned), rank(true))[0, 1]

    ring = critter.learn(senses, h.actions)
    chain = critter.learn(senses, h.actions, ring=False)
    assert ring.dead == [2, 9, 15] and ring.parameters["ring"] is True
    assert list(ring.sensoria[0].sensors) == live
    assert ring.sensoria[0].neighbours_chosen_by == "tour"
    assert chain.sensoria[0].neighbours_chosen_by in ("d1", "scaled")
    assert rank_agreement(np.asarray(ring.sensoria[0].positions)) > 0.95
    assert rank_agreement(np.asarray(chain.sensoria[0].positions)) < 0.8


def test_import_dpslam_takes_the_action_quantile(shared_data):
    duke = critter.import_dpslam(shared_data / "duke_loop5.log", action_quantile=1.0)
    assert duke.metadata["actions"][0]["quantile"] == 1.0
    assert duke.metadata["actions"][0]["clipped_steps"] == 0
    default = critter.import_dpslam(shared_data / "duke_loop5.log")
    assert default.metadata["actions"][0]["quantile"] == 0.98
    assert default.metadata["actions"][0]["clipped_steps"] > 0
    with pytest.raises(ValueError, match="option action_quantile takes a number greater than 0"):
        critter.import_dpslam(shared_data / "duke_loop5.log", action_quantile=0)


def test_import_carmen_takes_the_scan_lines(tmp_path):
    log = tmp_path / "raw.log"
    log.write_text(
        "ODOM 0 0 0 0 0 0 1.0 h 1.0\n"
        "RAWLASER1 0 -1.57 3.14 1.57 8.0 0.01 0 2 1.5 2.5 0 1.1 h 1.1\n"
        "RLASER 2 5 6 7 7 7 0 0 0 1.15 h 1.15\n"
        "ODOM 1 0 0 0 0 0 1.2 h 1.2\n"
        "RAWLASER1 0 -1.57 3.14 1.57 8.0 0.01 0 2 1.6 2.4 0 1.3 h 1.3\n"
        "RLASER 2 7 8 7 7 7 2 0 0 1.35 h 1.35\n")
    raw = critter.import_carmen(log)
    assert raw.metadata["scan_lines"] == "RAWLASER1"
    assert raw.senses.tolist() == [[1.5, 2.5], [1.6, 2.4]]
    rear = critter.import_carmen(log, scans="RLASER")
    assert rear.metadata["scan_lines"] == "RLASER"
    assert rear.senses.tolist() == [[5, 6], [7, 8]]
    with pytest.raises(ValueError, match="scans 'LASER' is not one of: auto, FLASER"):
        critter.import_carmen(log, scans="LASER")


def test_import_table_reads_any_robots_readings_and_pose(tmp_path):
    log = tmp_path / "robot.csv"
    log.write_text(
        "t,x,y,yaw,left,right\n"
        "0.0,0,0,0,1.5,2.5\n"
        "0.1,0.5,0,90,1.6,2.4\n"
        "0.2,0.5,0.25,90,1.7,2.3\n")
    h = critter.import_table(log, pose="x,y,yaw", heading_unit="deg", time="t")
    assert h.sense_names == ["s_left", "s_right"]
    assert h.senses.tolist() == [[1.5, 2.5], [1.6, 2.4], [1.7, 2.3]]
    # A quarter turn with 0.5 m ahead, then 0.25 m ahead along the new heading.
    assert h.actions[:, 0].tolist() == [1.0, 0.0, 0.0]
    assert h.actions[:2, 1].tolist() == pytest.approx([1.0, 0.5])
    assert h.metadata["log_format"] == "table"
    listed = critter.import_table(log, pose=["x", "y", "yaw"], heading_unit="deg", leave_out=["t"])
    assert listed.senses.tolist() == h.senses.tolist()
    with pytest.raises(ValueError, match="the header has no column 'theta'"):
        critter.import_table(log)
