"""The report's sections read only the files they are given: benchmarks by their declared rules."""

import pandas as pd

from traversability.report import benchmark_table, throughput_table


def _bench(path, seconds, rss):
    path.parent.mkdir(parents=True, exist_ok=True)
    pd.DataFrame({"s": [seconds], "max_rss": [rss]}).to_csv(path, sep="\t", index=False)
    return str(path)


def test_benchmarks_are_grouped_by_the_rule_declared_for_each_file(tmp_path):
    files = [
        _bench(tmp_path / "simulate" / "a-none-random.tsv", 2.0, 100.0),
        _bench(tmp_path / "train" / "selection" / "net-classification-0.tsv", 5.0, 900.0),
        _bench(tmp_path / "simulate" / "b-none-random.tsv", 3.0, 150.0),
    ]
    empty = tmp_path / "crop" / "a-none-random.tsv"
    empty.parent.mkdir()
    empty.write_text("")  # a job killed before it wrote: skipped
    _bench(tmp_path / "simulate" / "stale.tsv", 99.0, 1.0)  # on disk, not declared: not read
    table = benchmark_table([*files, str(empty)], ["simulate", "train", "simulate", "crop"])
    assert table["rule"].tolist() == ["simulate", "train"]
    simulate = table.iloc[0]
    assert simulate["jobs"] == 2 and simulate["total wall time (s)"] == 5.0 and simulate["longest job (s)"] == 3.0
    assert simulate["largest peak memory (MB)"] == 150.0


def test_peak_memory_is_the_kernels_from_each_jobs_log_where_it_records_it(tmp_path):
    # max_rss, sampled every 30 s after a job's first 30 s, missed the training's peak: its log has it
    files = [
        _bench(tmp_path / "train" / "a.tsv", 100.0, 700.0),
        _bench(tmp_path / "train" / "b.tsv", 100.0, 800.0),
        _bench(tmp_path / "crop" / "a.tsv", 1.0, 300.0),
    ]
    logs = [tmp_path / "a.log", tmp_path / "b.log", tmp_path / "missing.log"]
    logs[0].write_text(
        "2026-12-24 09:38:30,484 rule train INFO: start-up 4.55 s\n"
        "2026-12-24 09:51:31,484 rule train INFO: work 781.00 s, peak memory 1900 MB\n"
    )
    logs[1].write_text(  # no work line
        "2026-12-24 09:38:30,484 rule train INFO: start-up 4.55 s\n2026-12-24 09:40:00,000 rule train ERROR: killed\n"
    )
    table = benchmark_table(files, ["train", "train", "crop"], [str(f) for f in logs]).set_index("rule")
    assert table.loc["train", "largest peak memory (MB)"] == 1900.0  # a's log, over b's sampled 800
    assert table.loc["train", "largest sampled max_rss (MB)"] == 800.0
    assert table.loc["crop", "largest peak memory (MB)"] == 300.0  # no log: the sampled figure


def _log(path, rule, start_up_at, start_up, ended_at, work):
    """A job log as run_script writes it: the start-up line and, at the end, the work line."""
    path.write_text(
        f"2026-12-24 {start_up_at} rule {rule} INFO: start-up {start_up:.2f} s\n"
        f"2026-12-24 {ended_at} rule {rule} INFO: work {work:.2f} s, peak memory 500 MB\n"
    )
    return str(path)


def test_the_timeline_puts_jobs_that_ran_at_once_in_different_slots(tmp_path):
    from traversability import plots
    from traversability.report.tables import job_timeline
    from traversability.workflow import job_log_record

    record = job_log_record(
        "2026-12-24 10:00:02,000 rule simulate INFO: start-up 2.00 s\n"
        "2026-12-24 10:01:02,500 rule simulate INFO: work 60.50 s, peak memory 400 MB\n"
    )
    assert record["ended"] - record["started"] == 62.5  # from the process's start to the work's end
    assert record["work"] == 60.5 and record["start_up"] == 2.0 and record["peak_memory_mb"] == 400.0
    logs = [
        _log(tmp_path / "a.log", "simulate", "10:00:02,000", 2.0, "10:01:00,000", 58.0),  # 0.0-1.0 min
        _log(tmp_path / "b.log", "simulate", "10:00:32,000", 2.0, "10:02:00,000", 88.0),  # 0.5-2.0, beside a
        # began 3 s before a's log ended (its process still exiting): a's slot all the same
        _log(tmp_path / "c.log", "train", "10:00:59,000", 2.0, "10:04:00,000", 181.0),  # 0.95-4.0
        _log(tmp_path / "d.log", "crop", "10:02:30,000", 0.0, "10:02:42,000", 12.0),  # 2.5-2.7: b's slot free
        str(tmp_path / "missing.log"),  # a job without a log is left out
        # a job of an earlier run that this one did not run again: left out, and counted
        _log(tmp_path / "e.log", "terrain", "08:00:02,000", 2.0, "08:00:10,000", 8.0),
    ]
    frame = job_timeline(logs, ["simulate", "simulate", "train", "crop", "crop", "terrain"])
    assert frame.attrs["earlier_jobs"] == 1
    assert frame["rule"].tolist() == ["simulate", "simulate", "train", "crop"]
    assert frame["slot"].tolist() == [0, 1, 0, 1]
    assert frame["start"].iloc[0] == 0.0 and frame["end"].max() == 4.0
    assert len(job_timeline(logs, ["simulate"] * 6, pause=180.0)) == 5  # within 3 hours: one run
    assert job_timeline(logs[:5], ["simulate", "simulate", "train", "crop", "crop"], overlap=0.0)["slot"].tolist() == [
        0,
        1,
        2,
        0,
    ]
    fig = plots.timeline_figure(frame)
    assert "4 jobs in time: 4.0 minutes, the 2 slots" in fig.axes[0].get_title()
    assert fig.axes[0].get_xlabel() == "minutes since the first job began"
    plots.plt.close(fig)


def test_throughput_uses_the_simulate_rules_files(tmp_path):
    runs = tmp_path / "a-none-random.runs.parquet"
    pd.DataFrame({"duration": [10.0, 20.0]}).to_parquet(runs)
    labels = tmp_path / "a-none-random.parquet"
    pd.DataFrame({"label": [1, 0, 1]}).to_parquet(labels)
    files = [_bench(tmp_path / "simulate" / "a-none-random.tsv", 3.0, 100.0)]
    table = throughput_table(files, ["simulate"], [runs], [labels], pd.DataFrame({"epoch": [1]}))
    assert table["stage"].tolist() == ["simulate"]
    assert table.iloc[0]["rate"] == "real-time factor 10.0 per core"


def test_the_selection_tables_say_which_budget_each_stage_trained_on():
    from traversability.report import budget_sentence

    text = budget_sentence(
        {"final": {"epochs": 5, "samples_per_epoch": 30000}, "selection": {"epochs": 3, "samples_per_epoch": None}}
    )
    assert "final/</code> model trained for 5 epochs of 30,000 patches" in text
    assert "sample budget of 3 epochs of every training patch" in text
    assert budget_sentence(None) == ""


def test_the_summary_names_the_real_terrains_kept_for_validation():
    from traversability.report import summary_section

    per_map = pd.DataFrame({"runs": [10, 5], "failed runs": [1, 0]})
    metrics = {
        "model": {"architecture": "dense-microresnet-w8"},
        "val": {"roc_auc": 0.88, "accuracy": 0.8, "maps": {"bars1": {"roc_auc": 0.8}, "ridges": {"roc_auc": 0.931}}},
        "test": {"roc_auc": 0.92, "accuracy": 0.85},
    }
    patch = {"size": 74}
    text = "".join(
        summary_section(per_map, 2, 100, patch, 0.2, 2.0, metrics, "", {"bars1": "train", "ridges": "validation"})
    )
    assert "0.880</b> on validation runs (0.931 on ridges: the terrains kept for validation only)" in text
    assert "bars1" not in text
    assert "kept for validation" not in "".join(summary_section(per_map, 2, 100, patch, 0.2, 2.0, metrics, ""))


def test_the_robustness_section_gives_the_accuracy_on_the_terrains_the_simulator_decides(tmp_path):
    from traversability.io import write_json
    from traversability.report import robustness_section

    summary, figures = tmp_path / "summary.json", tmp_path / "figures.json"
    write_json([], figures)
    scores = {"corridor": 2 / 3, "all": 0.915}
    write_json({"accuracy": scores}, summary)  # an earlier run's summary: no decided terrains
    text = "".join(robustness_section(str(figures), str(summary)))
    assert "corridor 67 %" in text and "undecided" not in text
    write_json(
        {
            "accuracy": scores,
            "decided_accuracy": {"corridor": 1.0, "all": 0.98},
            "undecided": {"corridor": 6, "all": 14},
        },
        summary,
    )
    text = "".join(robustness_section(str(figures), str(summary)))
    assert "corridor 67 %" in text and "corridor 100 % (6 undecided)" in text and "all 98 % (14 undecided)" in text
