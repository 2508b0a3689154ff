import pytest
import torch

from harness.errors import HarnessError
from harness.perception.checkpoint import cached_model, load_checkpoint, round_to_stored_precision, save_checkpoint
from harness.perception.frcnn import FrcnnDetector
from harness.perception.model import ModelConfig, build_model, parameter_count
from harness.perception.train import new_model
from harness.plugins import build

SMALL = ModelConfig(width=16, box_head_dim=32)


def test_model_is_small_and_init_is_seeded():
    m = build_model()
    assert 0.2e6 < parameter_count(m) < 1.0e6
    a, b, c = new_model(SMALL, 1), new_model(SMALL, 1), new_model(SMALL, 2)
    sa, sb, sc = a.state_dict(), b.state_dict(), c.state_dict()
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    assert not all(torch.equal(sa[k], sc[k]) for k in sa)


def test_round_trip_keeps_config_meta_and_outputs(tmp_path):
    m = new_model(SMALL, 0).eval()
    p = save_checkpoint(tmp_path / "m.pt", m, SMALL, {"stage": "test", "epochs": 3})
    blob = torch.load(p, weights_only=True)  # loads without pickle of code
    assert blob["meta"]["epochs"] == 3
    m2, cfg, meta = load_checkpoint(p)
    assert cfg == SMALL and meta["stage"] == "test"
    x = torch.rand(1, 1, 96, 128)
    with torch.inference_mode():
        f1, f2 = m.backbone(x), m2.backbone(x)
    assert list(f1) == ["0", "1"]  # stride 8 and stride 16
    # fp16 storage: close, not equal
    assert all(torch.allclose(f1[k], f2[k], atol=2e-2, rtol=2e-2) for k in f1)
    assert not all(torch.equal(f1[k], f2[k]) for k in f1)
    # what training evaluates before saving is exactly what the file holds
    round_to_stored_precision(m)
    with torch.inference_mode():
        f3 = m.backbone(x)
    assert all(torch.equal(f3[k], f2[k]) for k in f1)


def test_missing_checkpoint_is_one_clear_error(tmp_path):
    with pytest.raises(HarnessError, match="nope.pt: no such file"):
        load_checkpoint(tmp_path / "nope.pt")
    with pytest.raises(HarnessError, match="nope.pt"):
        build("detector", "frcnn", {"checkpoint": str(tmp_path / "nope.pt")})


def test_truncated_checkpoint_is_one_clear_error(tmp_path):
    p = save_checkpoint(tmp_path / "m.pt", new_model(SMALL, 0), SMALL, {})
    data = p.read_bytes()
    bad = tmp_path / "cut.pt"
    bad.write_bytes(data[: len(data) // 2])
    with pytest.raises(HarnessError, match="cut.pt: truncated"):
        load_checkpoint(bad)
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint at all")
    with pytest.raises(HarnessError, match="junk.pt: truncated or not a torch checkpoint"):
        load_checkpoint(junk)


def test_mismatched_checkpoint_is_one_clear_error(tmp_path):
    p = tmp_path / "other.pt"
    torch.save({"weights": torch.zeros(3)}, p)
    with pytest.raises(HarnessError, match="other.pt: not a harness detector checkpoint"):
        load_checkpoint(p)
    # weights of one architecture declared as another
    good = save_checkpoint(tmp_path / "m.pt", new_model(SMALL, 0), SMALL, {})
    blob = torch.load(good, weights_only=True)
    blob["model_config"]["width"] = 24
    torch.save(blob, tmp_path / "lie.pt")
    with pytest.raises(HarnessError, match="lie.pt: weights do not match"):
        load_checkpoint(tmp_path / "lie.pt")
    blob["model_config"] = {"widht": 16}
    torch.save(blob, tmp_path / "key.pt")
    with pytest.raises(HarnessError, match="key.pt: architecture mismatch"):
        load_checkpoint(tmp_path / "key.pt")
    blob["format_version"] = 99
    torch.save(blob, tmp_path / "ver.pt")
    with pytest.raises(HarnessError, match="ver.pt: format version 99"):
        load_checkpoint(tmp_path / "ver.pt")


def test_cached_model_loads_once(tmp_path):
    p = save_checkpoint(tmp_path / "m.pt", new_model(SMALL, 0), SMALL, {})
    a, _, _ = cached_model(p)
    b, _, _ = cached_model(p)
    assert a is b
    d1 = FrcnnDetector(FrcnnDetector.Options(checkpoint=str(p), runtime="torch"))
    d2 = FrcnnDetector(FrcnnDetector.Options(checkpoint=str(p), runtime="torch"))
    assert d1.model is d2.model is a


def test_inference_model_has_batchnorm_folded_and_same_outputs(tmp_path):
    m = new_model(SMALL, 0)
    g = torch.Generator().manual_seed(3)
    for mod in m.modules():  # non-trivial running statistics, as after training
        if isinstance(mod, torch.nn.BatchNorm2d):
            mod.running_mean.copy_(torch.randn(mod.num_features, generator=g) * 0.1)
            mod.running_var.copy_(torch.rand(mod.num_features, generator=g) + 0.5)
    p = save_checkpoint(tmp_path / "bn.pt", m, SMALL, {})
    plain, _, _ = load_checkpoint(p)
    fused, _, _ = cached_model(p)
    assert any(isinstance(x, torch.nn.BatchNorm2d) for x in plain.modules())
    assert not any(isinstance(x, torch.nn.BatchNorm2d) for x in fused.modules())
    x = torch.rand(1, 1, 96, 128, generator=g)
    with torch.inference_mode():
        a, b = plain.backbone(x), fused.backbone(x)
    assert all(torch.allclose(a[k], b[k], atol=1e-4) for k in a)
    assert not all(torch.equal(a[k], b[k]) for k in a)  # it did change the arithmetic
