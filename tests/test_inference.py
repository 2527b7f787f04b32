"""The inference engine's seams: devices, the score convention, the same scores whatever
the patches come from, checkpoints, and evaluation through a given PatchStore."""

import numpy as np
import pandas as pd
import pytest
import torch
from torch import nn

from traversability import inference
from traversability.dataset import PatchStore
from traversability.errors import InputError
from traversability.models import build_model
from traversability.patches import PatchGeometry

SIZE = 40


@pytest.fixture
def patches():
    rng = np.random.default_rng(0)
    out = rng.normal(0, 0.02, (70, SIZE, SIZE)).astype(np.float32)
    out[::2, :, 25:30] += 0.2
    return out


def test_devices_resolve_by_name_and_models_tell_theirs():
    auto = inference.resolve_device()
    assert auto == inference.resolve_device("auto") == torch.device("cuda" if torch.cuda.is_available() else "cpu")
    assert inference.resolve_device("cpu") == torch.device("cpu")
    with pytest.raises(ValueError, match="^gpu7: not a torch device"):
        inference.resolve_device("gpu7")
    assert inference.model_device(build_model("microresnet-3x3", input_size=SIZE)) == torch.device("cpu")
    assert inference.model_device(torch.nn.ReLU()) == torch.device("cpu")  # no parameters


def test_scores_are_the_traversable_probability_or_the_predicted_advancement(patches):
    torch.manual_seed(0)
    for task in ("classification", "regression"):
        model = build_model("microresnet-7x7-se", task, SIZE).eval()
        with torch.no_grad():
            output = model(torch.from_numpy(patches).unsqueeze(1))
        expected = torch.softmax(output, 1)[:, 1] if task == "classification" else output[:, 0]
        got = inference.predict_patches(model, patches, batch_size=16)
        assert got.dtype == np.float32 and got.shape == (len(patches),)
        np.testing.assert_allclose(got, expected.numpy(), atol=1e-5)
    assert len(inference.predict_patches(model, np.empty((0, SIZE, SIZE), np.float32))) == 0


def test_a_table_and_an_array_of_the_same_patches_score_alike_and_leave_the_model_as_it_was(patches, tmp_path):
    np.save(tmp_path / "p.npy", patches)
    table = pd.DataFrame(
        {"patch_file": "p.npy", "patch_index": np.arange(len(patches))[::-1], "label": 0, "advancement": 0.0}
    )
    model = build_model("microresnet-3x3-se", input_size=SIZE).train()
    from_table = inference.predict_table(model, table, PatchStore(root=tmp_path), batch_size=16)
    np.testing.assert_array_equal(from_table, inference.predict_patches(model, patches[::-1], batch_size=16))
    assert model.training
    features = inference.embed_table(model, table, PatchStore(root=tmp_path), batch_size=16)
    np.testing.assert_array_equal(features, inference.embed_features(model, patches[::-1], batch_size=16))
    assert model.training


def test_scores_do_not_depend_on_the_threads_that_run_the_batches(patches, tmp_path):
    np.save(tmp_path / "p.npy", patches)
    table = pd.DataFrame(
        {"patch_file": "p.npy", "patch_index": np.arange(len(patches))[::-1], "label": 0, "advancement": 0.0}
    )
    model = build_model("microresnet-3x3-se", input_size=SIZE)
    before = torch.get_num_threads()
    try:
        torch.set_num_threads(1)  # one loop
        alone = inference.predict_table(model, table, PatchStore(root=tmp_path), batch_size=8)
        torch.set_num_threads(2)  # a worker thread per torch thread, chunks in flight
        shared = inference.predict_table(model, table, PatchStore(root=tmp_path), batch_size=8)
        assert torch.get_num_threads() == 2  # the caller's count, restored
    finally:
        torch.set_num_threads(before)
    np.testing.assert_allclose(shared, alone, atol=1e-6)
    assert len(np.unique(alone)) > len(alone) // 2  # the patches' own scores, each in its row


def test_a_checkpoint_loads_onto_the_device_asked_and_evaluates_through_the_given_store(patches, tmp_path):
    labels = (np.arange(len(patches)) % 2 == 0).astype(np.int64)
    data = tmp_path / "data"
    data.mkdir()
    np.save(data / "p.npy", patches)
    table = pd.DataFrame(
        {
            "map": "a",
            "patch_file": "p.npy",
            "patch_index": np.arange(len(patches)),
            "label": labels,
            "advancement": labels * 0.5,
        }
    )
    table.to_parquet(tmp_path / "test.parquet")
    table.iloc[:0].to_parquet(tmp_path / "empty.parquet")
    model = build_model("microresnet-3x3", input_size=SIZE).eval()
    meta = {
        "architecture": "microresnet-3x3",
        "task": "classification",
        "epoch": 1,
        "patch": PatchGeometry(0.3, 0.5, 0.02).to_dict(),
    }
    assert meta["patch"]["size"] == SIZE
    inference.save_checkpoint(tmp_path / "m.pt", model, meta)
    loaded, loaded_meta = inference.load_checkpoint(tmp_path / "m.pt", device="cpu")
    assert loaded_meta == meta and not loaded.training and inference.model_device(loaded) == torch.device("cpu")
    metrics, predictions = inference.evaluate_splits(
        tmp_path / "m.pt",
        {"test": tmp_path / "test.parquet", "evaluation": tmp_path / "empty.parquet"},
        store=PatchStore(root=data),
    )
    assert metrics["model"] == {"architecture": "microresnet-3x3", "task": "classification", "epoch": 1}
    assert metrics["test"]["samples"] == len(patches) and metrics["evaluation"] == {"samples": 0}
    assert list(predictions["split"].unique()) == ["test"] and "patch_file" not in predictions
    np.testing.assert_allclose(predictions["probability"], inference.predict_patches(model, patches), atol=1e-6)


def test_a_compiled_model_is_redone_when_the_weights_change_and_eager_when_compiling_fails(monkeypatch, caplog):
    calls = []

    def fake_compile(net, **options):
        calls.append(options)
        return net

    monkeypatch.setattr(torch, "compile", fake_compile)
    model = build_model("microresnet-7x7", "classification", 40).eval()
    first = inference.compiled_model(model, torch.device("cpu"), "float32", 8, 40, threads=1)
    assert (
        inference.compiled_model(model, torch.device("cpu"), "float32", 8, 40, threads=1) is first and len(calls) == 1
    )
    other = inference.compiled_model(model, torch.device("cpu"), "float32", 8, 40, threads=2)  # another setting
    assert inference.compiled_model(model, torch.device("cpu"), "float32", 8, 40, threads=1) is first  # both kept
    assert other is not first and len(calls) == 2
    with torch.no_grad():
        model.fc.bias.add_(1.0)  # an in-place write, as an optimiser step makes
    changed = inference.compiled_model(model, torch.device("cpu"), "float32", 8, 40, threads=1)
    assert changed is not first and len(calls) == 3
    assert torch.equal(changed.fc.bias, model.fc.bias.detach())

    def failing(x):
        raise RuntimeError("no C++ compiler")

    monkeypatch.setattr(torch, "compile", lambda net, **options: failing)
    with caplog.at_level("WARNING", logger="traversability.inference"):
        net = inference.compiled_model(model, torch.device("cpu"), "float32", 16, 40)
    assert isinstance(net, nn.Module) and "torch.compile failed (RuntimeError: no C++ compiler)" in caplog.text
    assert torch.isfinite(net(torch.zeros(2, 1, 40, 40))).all()  # the eager copy answers


@pytest.mark.parametrize("architecture", ["microresnet-7x7-se", "original"])
def test_the_inference_copy_folds_batch_norms_and_computes_the_same(architecture):
    torch.manual_seed(1)
    model = build_model(architecture, "classification", 40).eval()
    for module in model.modules():
        if isinstance(module, nn.BatchNorm2d):
            module.running_mean.uniform_(-0.1, 0.1)
            module.running_var.uniform_(0.5, 2.0)
    net = inference.inference_copy(model)
    kinds = [type(m) for m in net.modules()]
    assert nn.BatchNorm2d not in kinds
    # MicroResNet's pre-activation batch norms follow a sum, not a convolution: they stay as a multiply-add
    assert kinds.count(inference.ScaleShift) == (3 if architecture.startswith("microresnet") else 0)
    x = torch.randn(16, 1, 40, 40) * 0.1
    with torch.no_grad():
        np.testing.assert_allclose(net(x).numpy(), model(x).numpy(), atol=1e-5)
    assert model.training is False and any(isinstance(m, nn.BatchNorm2d) for m in model.modules())


def _trained_like(architecture, task, seed):
    """A model with random weights and batch-norm statistics that differ from their defaults."""
    torch.manual_seed(seed)
    model = build_model(architecture, task, SIZE)
    for module in model.modules():
        if isinstance(module, nn.BatchNorm2d):
            module.running_mean.uniform_(-0.1, 0.1)
            module.running_var.uniform_(0.5, 2.0)
    with torch.no_grad():
        model.fc.weight.mul_(300.0)  # scores spread over (0, 1), not all near 0.5
    return model.eval()


def test_an_ensemble_averages_its_members_probabilities_and_their_mirror(patches, tmp_path):
    geometry = PatchGeometry(0.3, 0.5, 0.02).to_dict()
    members = [_trained_like("microresnet-7x7-se", "classification", seed) for seed in (1, 2)]
    paths = []
    for seed, model in zip((1, 2), members):
        paths.append(tmp_path / "final" / f"microresnet-7x7-se-classification-{seed}.pt")
        meta = {"architecture": "microresnet-7x7-se", "task": "classification", "patch": geometry, "epoch": 3}
        inference.save_checkpoint(paths[-1], model, {**meta, "parameters": 10, "settings": {"seed": seed}})
    single = [inference.predict_patches(m, patches) for m in members]
    mirrored = [inference.predict_patches(m, patches[:, ::-1]) for m in members]

    meta = inference.write_ensemble(paths, tmp_path / "plain.pt")
    assert meta["architecture"] == "ensemble" and meta["parameters"] == 20 and meta["mirror"] is False
    assert [m["model"] for m in meta["members"]] == [f"final/{p.stem}" for p in paths]
    assert [m["seed"] for m in meta["members"]] == [1, 2]
    plain, loaded_meta = inference.load_checkpoint(tmp_path / "plain.pt")
    assert loaded_meta == meta
    np.testing.assert_allclose(inference.predict_patches(plain, patches), np.mean(single, 0), atol=1e-5)

    inference.write_ensemble(paths, tmp_path / "mirror.pt", mirror=True)
    both, _ = inference.load_checkpoint(tmp_path / "mirror.pt")
    expected = np.mean(single + mirrored, 0)
    np.testing.assert_allclose(inference.predict_patches(both, patches), expected, atol=1e-5)
    assert np.abs(expected - np.mean(single, 0)).max() > 0.01  # the mirror changes the scores
    assert inference.interpretable(both) is both.members[0] and inference.interpretable(members[0]) is members[0]


def test_an_ensemble_of_models_of_different_kinds_is_refused_naming_the_file(tmp_path):
    paths = []
    for task, seed in (("classification", 0), ("regression", 1)):
        paths.append(tmp_path / f"{task}.pt")
        meta = {"architecture": "microresnet-3x3", "task": task, "patch": PatchGeometry(0.3, 0.5, 0.02).to_dict()}
        inference.save_checkpoint(paths[-1], _trained_like("microresnet-3x3", task, seed), meta)
    with pytest.raises(InputError, match=r"regression\.pt: task or patch geometry differs"):
        inference.write_ensemble(paths, tmp_path / "e.pt")
    with pytest.raises(InputError, match="at least one member"):
        inference.write_ensemble([], tmp_path / "e.pt")
    assert not (tmp_path / "e.pt").exists()
