"""`--ppo.mixed-precision auto`: bf16 only where it is native and faster, each branch forced."""

from __future__ import annotations

import pytest
import torch

from footfall.training import precision
from footfall.training.precision import choose_precision

SHAPES = dict(obs_dim=53, act_dim=10, hidden_dims=(256, 256, 256), batch=512)


def _cpu(monkeypatch, capability: str, bf16_instructions: bool, bf16_speed=None, fp32_speed=100.0):
    monkeypatch.setattr(torch.backends.cpu, "get_cpu_capability", lambda: capability)
    monkeypatch.setattr(torch.cpu, "_is_avx512_bf16_supported", lambda: bf16_instructions)
    monkeypatch.setattr(torch.cpu, "_is_amx_tile_supported", lambda: False)
    if bf16_speed is not None:
        monkeypatch.setattr(precision, "update_samples_per_s",
                            lambda mixed, *a, **k: bf16_speed if mixed else fp32_speed)


def test_an_avx2_cpu_updates_in_fp32_and_says_why(monkeypatch):
    _cpu(monkeypatch, "AVX2", bf16_instructions=False)
    choice = choose_precision("auto", "cpu", **SHAPES)
    assert not choice.mixed_precision
    assert choice.reason == "update in fp32: this CPU has no native bf16 (AVX2)"


def test_avx512_without_bf16_instructions_is_emulated(monkeypatch):
    _cpu(monkeypatch, "AVX512", bf16_instructions=False)
    assert not choose_precision("auto", "cpu", **SHAPES).mixed_precision


@pytest.mark.parametrize("bf16_speed, chosen", [(300.0, True), (105.0, False)])
def test_native_bf16_is_taken_only_when_the_measurement_finds_it_faster(monkeypatch, bf16_speed, chosen):
    _cpu(monkeypatch, "AVX512", bf16_instructions=True, bf16_speed=bf16_speed)
    choice = choose_precision("auto", "cpu", **SHAPES)
    assert choice.mixed_precision is chosen
    assert choice.fp32_samples_per_s == 100.0 and choice.bf16_samples_per_s == bf16_speed
    assert ("3.0x fp32" in choice.reason) if chosen else ("only 1.05x" in choice.reason)


@pytest.mark.parametrize("asked", ["true", "false"])
def test_an_explicit_choice_is_kept_whatever_the_cpu(monkeypatch, asked):
    _cpu(monkeypatch, "AVX2", bf16_instructions=False)
    choice = choose_precision(asked, "cpu", **SHAPES)
    assert choice.mixed_precision is (asked == "true") and choice.reason.endswith("as asked")


def test_cuda_takes_bf16_where_the_device_supports_it(monkeypatch):
    monkeypatch.setattr(torch.cuda, "get_device_name", lambda d=None: "NVIDIA H100")
    for supported in (True, False):
        monkeypatch.setattr(torch.cuda, "is_bf16_supported", lambda: supported)
        assert choose_precision("auto", "cuda:0", **SHAPES).mixed_precision is supported


def test_the_measurement_is_real_and_quick():
    import time
    t0 = time.perf_counter()
    rate = precision.update_samples_per_s(False, **SHAPES)
    assert rate > 0 and time.perf_counter() - t0 < 5.0


def test_the_update_measurement_sizes_the_critic_on_its_own(monkeypatch):
    layers = []

    class Recorded(torch.nn.Linear):
        def __init__(self, n_in, n_out, *args, **kwargs):
            layers.append((n_in, n_out))
            super().__init__(n_in, n_out, *args, **kwargs)

    monkeypatch.setattr(torch.nn, "Linear", Recorded)
    precision.update_samples_per_s(False, **{**SHAPES, "batch": 8}, repeats=1, critic_hidden_dims=(16,))
    assert layers == [(53, 256), (256, 256), (256, 256), (256, 10), (53, 16), (16, 1)]
