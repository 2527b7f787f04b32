"""The fit's parts on tiny cases (seconds): parameters and their scales, CMA-ES rounds that
are deterministic and resumable from their files, a candidate driving recorded runs again,
the score, the agreement measures and the fitted robot's entry."""

import numpy as np
import pandas as pd
import pytest

from traversability import fit
from traversability import reference_runs as rr
from traversability.errors import ConfigError
from traversability.robots import parse_robot
from traversability.simulation import Physics

SPACE = [fit.Parameter("speed", 0.04, 0.2), fit.Parameter("wheel_force", 2.0, 30.0, log=True)]
SETTINGS = {"sigma": 0.3, "population": 6, "seed": 3}


def test_parameters_scale_and_config_errors():
    speed, force = SPACE
    assert speed.value(speed.unit(0.1)) == pytest.approx(0.1)
    assert force.value(0.5) == pytest.approx(np.sqrt(2.0 * 30.0))  # the geometric middle
    assert force.value(2.0) == pytest.approx(30.0)  # clipped to the range
    space = fit.parameters({"friction": {"range": [0.2, 2.0], "log": True}}, "generated_wheeled", "fit.parameters")
    assert space == [fit.Parameter("friction", 0.2, 2.0, True)]
    with pytest.raises(ConfigError, match="config key fit.parameters.grip: not a parameter of kind generated_wheeled"):
        fit.parameters({"grip": {"range": [0, 1]}}, "generated_wheeled", "fit.parameters")
    with pytest.raises(ConfigError, match=r"fit.parameters.mass.range: \[5, 1\] must rise"):
        fit.parameters({"mass": {"range": [5, 1]}}, "generated_wheeled", "fit.parameters")


def test_values_go_into_the_entry_and_the_entry_parses():
    entry = {"kind": "urdf", "urdf": "husky/husky.urdf", "controller": {"type": "wheels", "joints": {"a": 1}}}
    fitted = fit.fitted_entry(entry, {"controller.force": 12.345678, "friction": 0.7})
    assert fitted["controller"] == {"type": "wheels", "joints": {"a": 1}, "force": 12.35}
    assert fitted["friction"] == 0.7 and "force" not in entry["controller"]  # a copy
    wheeled = fit.fitted_entry({"kind": "generated_wheeled"}, {"speed": 0.0812345, "wheel_force": 4.0})
    robot = parse_robot("fitted", wheeled)
    assert robot.controller.speed == pytest.approx(0.08123) and robot.controller.force == 4.0
    start = fit.initial_unit({"kind": "generated_wheeled", "speed": 0.12}, SPACE)
    assert start == pytest.approx([0.5, SPACE[1].unit(10.0)])  # wheel_force: the kind's default 10
    # a URDF's mass is a fit parameter that starts from the file's own (pybullet_data's Husky: 50 kg)
    mass = fit.parameters({"mass": {"range": [25.0, 100.0], "log": True}}, "urdf", "fit.parameters")
    assert mass[0].value(fit.initial_unit(entry, mass)[0]) == pytest.approx(50.0, abs=0.1)
    robot = parse_robot("fitted", fit.fitted_entry(entry, {"mass": 80.0}))
    assert robot.body.mass == 80.0


def rounds(count, objective, start=(0.9, 0.9)):
    """``count`` CMA-ES rounds on ``objective`` (of the values), every state through a pickle."""
    state, history = None, []
    scores = None
    for _ in range(count):
        state, candidates = fit.propose(state, scores, SPACE, SETTINGS, start)
        state = pickle_round_trip(state)
        scores = [objective(c["values"]) for c in candidates]
        history.append([dict(c, score=s) for c, s in zip(candidates, scores)])
    return state, history


def pickle_round_trip(state):
    import pickle

    return pickle.loads(pickle.dumps(state))


def test_cma_rounds_are_deterministic_resumable_and_find_the_minimum():
    def objective(values):  # minimum at speed 0.08 m/s, wheel force 6 N m
        return (values["speed"] - 0.08) ** 2 / 0.01 + np.log(values["wheel_force"] / 6.0) ** 2

    state, history = rounds(12, objective)
    _, again = rounds(12, objective)
    assert history == again  # the same seed, the same rounds
    for r, round_ in enumerate(history):
        for c in round_:
            c["round"] = r
    result = fit.finish(state, history, SPACE)
    assert result["best"]["values"]["speed"] == pytest.approx(0.08, abs=0.01)
    assert result["best"]["values"]["wheel_force"] == pytest.approx(6.0, rel=0.2)
    assert np.mean(history[-1][0]["score"]) < np.mean([c["score"] for c in history[0]])
    assert all(u["cma_std"] > 0 and u["top"] == 5 for u in result["uncertainty"].values())
    # resuming from round 5's file gives round 6 as the uninterrupted search did
    state5, _ = rounds(5, objective)
    scores5 = [c["score"] for c in history[4]]
    _, round6 = fit.propose(state5, scores5, SPACE, SETTINGS, None)
    assert [c["values"] for c in round6] == [c["values"] for c in history[5]]


def test_agreement_measures():
    recorded = {"a": 0.5, "b": 0.6, "c": 0.7}
    measures = fit.agreement(recorded, {"a": 0.55, "b": 0.65, "c": 0.8}, "abc")
    assert measures["maps"] == ["a", "b", "c"] and measures["spearman"] == pytest.approx(1.0)
    assert measures["mean_abs_difference"] == pytest.approx(0.2 / 3)
    assert fit.agreement(recorded, {"a": 0.8, "b": 0.6, "c": 0.5}, "abc")["spearman"] == -1.0
    assert np.isnan(fit.agreement(recorded, recorded, ["a"])["spearman"])


def test_a_candidate_drives_the_recorded_runs_again_and_scores_them():
    """A straight recorded run at 0.08 m/s on flat ground: driven again at 0.08 m/s it scores
    far better than at 0.15 m/s, poses read at the recorded times."""
    rate, seconds = 50.0, 4.0
    t = np.arange(int(seconds * rate)) / rate + 0.02
    recorded = pd.DataFrame(
        {"run": 0, "t": t, "x": -0.5 + 0.08 * t, "y": 0.0, "z": 0.0, "roll": 0.0, "pitch": 0.0, "yaw": 0.0}
    )
    flat = (np.zeros((100, 100), np.float32), 0.02, None)
    rule = rr.LabelRule(t_min=0.5, t_max=3.0, threshold=0.10)
    scores = {}
    for speed in (0.08, 0.15):
        entry = {"kind": "generated_wheeled", "speed": speed}
        driven = fit.drive_maps(entry, "p", {"flat": flat}, {"flat": recorded}, Physics())
        cut, simulated = driven["flat"]
        assert list(simulated.columns) == [*rr.COLUMNS, "clock"]
        np.testing.assert_allclose(simulated["t"], recorded["t"][: len(simulated)])
        scores[speed] = fit.score({"flat": fit.compare(cut, simulated, rule)})
        advanced = rr.advancements(simulated, rule)["advancement"].median()
        assert advanced == pytest.approx(speed * 1.5, rel=0.25)  # 75 rows at 50 Hz: 1.5 s
    assert scores[0.08] < 0.5 < scores[0.15]


def test_the_headings_turn_counts_in_the_distance_only_where_a_fit_weighs_it():
    """A recorded run that turns 0.1 rad/s against a simulated one as fast that drives straight:
    the heading term sees them apart (the turns differ by 0.15 rad over 1.5 s), the others do
    not; its weight is 0 unless the fit's weights give it one."""
    t = np.arange(300) / 50.0
    straight = pd.DataFrame({"run": 0, "t": t, "x": 0.1 * t, "y": 0.0, "z": 0.0, "roll": 0.0, "pitch": 0.0, "yaw": 0.0})
    turning = straight.assign(yaw=0.1 * t)  # the same progress along each row's heading, nearly
    rule = rr.LabelRule(t_min=0.5, t_max=4.0, threshold=0.10)
    default = fit.compare(turning, straight, rule)
    assert default["terms"]["heading_change"] == pytest.approx(0.15 / fit.HEADING_SCALE, rel=0.01)
    assert default["terms"]["share"] == 0.0
    weighed = fit.compare(turning, straight, rule, {"heading_change": 2.0})
    assert weighed["distance"] == pytest.approx(default["distance"] + 2.0 * default["terms"]["heading_change"])
    assert fit.weights_of({"share": 3}) == {**fit.WEIGHTS, "share": 3.0}


def test_runs_stamped_by_another_clock_are_driven_by_the_robots():
    """A log of a simulator at half real time under a wall-clock logger: a row every 0.01 s
    of the robot's time, stamped 0.02 s apart, the robot at 0.15 m/s of its own time. Driven
    by the rows' clock (row_period 0.01) the commanded 0.15 m/s matches it; by the stamps,
    half that speed would."""
    rows = 400
    clock = np.arange(rows) * 0.01
    stamps = np.arange(rows) * 0.02
    recorded = pd.DataFrame(
        {"run": 0, "t": stamps, "x": -0.5 + 0.15 * clock, "y": 0.0, "z": 0.0, "roll": 0.0, "pitch": 0.0, "yaw": 0.0}
    )
    flat = (np.zeros((100, 100), np.float32), 0.02, None)
    rule = rr.LabelRule(t_min=0.5, t_max=6.0, threshold=0.10)
    timed = rr.with_clock(recorded, 0.01)
    np.testing.assert_allclose(timed["clock"], clock)
    scores = {}
    for name, table in (("clock", timed), ("stamps", recorded)):
        for speed in (0.075, 0.15):
            cut, simulated = fit.drive_maps(
                {"kind": "generated_wheeled", "speed": speed}, "p", {"flat": flat}, {"flat": table}, Physics()
            )["flat"]
            np.testing.assert_allclose(simulated["t"], recorded["t"][: len(simulated)])  # the label reads t
            scores[name, speed] = fit.score({"flat": fit.compare(cut, simulated, rule)})
    assert scores["clock", 0.15] < 0.3 < scores["clock", 0.075]
    assert scores["stamps", 0.075] < 0.3 < scores["stamps", 0.15]
    # max_time counts the robot's seconds: 2 s of it are 200 rows, 4 s of stamps
    cut = fit.truncated_like(timed, timed, 2.0)
    assert len(cut) == 201 and cut["t"].iloc[-1] == pytest.approx(4.0)


def test_the_report_section_shows_parameters_shares_and_agreement(tmp_path):
    from traversability.io import write_json
    from traversability.report.fits import fits_section

    bins = fit.HISTOGRAM_BINS
    hist = np.histogram(np.full(10, 0.11), bins)[0].tolist()

    def side(share, turn=0.01):
        return {
            "share": share,
            "stall_rate": 0.1,
            "flip_rate": 0.0,
            "histogram": hist,
            "heading_change_quartiles": [0.0, turn, 0.1],
        }

    summary = {
        "name": "pioneer_fitted",
        "best": {"values": {"speed": 0.0812}},
        "uncertainty": {"speed": {"cma_std": 0.004, "top_std": 0.003, "top": 5}},
        "parameters": [{"name": "speed", "low": 0.04, "high": 0.2, "log": False}],
        "maps": {
            "a": {"fit": True, "recorded": side(0.56, 0.05), "before": side(0.8), "after": side(0.6)},
            "b": {"fit": False, "recorded": side(0.71), "before": side(0.9), "after": side(0.7)},
        },
        "agreement": {
            when: {g: {"spearman": float("nan"), "mean_abs_difference": d} for g in ("fit", "held_out", "all")}
            for when, d in (("before", 0.2), ("after", 0.03))
        },
        "bins": bins.tolist(),
        "threshold": 0.1,
    }
    write_json(summary, tmp_path / "summary.json")
    text = "".join(fits_section([tmp_path / "summary.json"]))
    assert "<h3>pioneer_fitted</h3>" in text and "0.0812" in text and "held out" in text
    assert "<td>0.200</td><td>0.030</td>" in text and "<img" in text
    assert "<td>2.9 / 0.6 / 0.6</td>" in text  # the median turns, recorded / before / after
    assert fits_section([]) == []
