"""The PPO update's precision, chosen for the machine (`--ppo.mixed-precision auto`).

bf16 autocast halves the update's time where the hardware does bf16 natively (AVX512-BF16 or AMX
CPUs, CUDA devices of compute capability 8 and newer) and learns as much per sample. Where it is
not native it is emulated: on an AVX2 CPU a 3 x 256 MLP's forward and backward runs about 20x
slower in bf16 than in fp32. So `auto` takes fp32 unless bf16 is native, and on a CPU with native
bf16 it also times the update's own network shapes in both precisions (a fraction of a second)
and keeps bf16 only if it is faster.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import torch

PRECISIONS = ("auto", "true", "false")
# bf16 must beat fp32 by this factor to be chosen: within it, fp32's exactness wins.
_MIN_SPEEDUP = 1.15


@dataclass(frozen=True)
class PrecisionChoice:
    mixed_precision: bool  # bf16 autocast in the update
    reason: str  # one line, for the start line and the metadata
    capability: str  # torch's CPU kernel level (AVX2, AVX512, ...) or the CUDA device's name
    fp32_samples_per_s: float | None = None  # the start-up measurement, where one was made
    bf16_samples_per_s: float | None = None

    def record(self) -> dict:
        return asdict(self)


def cpu_has_native_bf16(capability: str | None = None) -> bool:
    """True when torch's CPU kernels run at AVX-512 (or above) and the CPU has AVX512-BF16 or AMX:
    below AVX-512, or without those instructions, bf16 is emulated in fp32."""
    capability = capability or torch.backends.cpu.get_cpu_capability()
    if not capability.upper().startswith(("AVX512", "AMX")):
        return False
    return bool(torch.cpu._is_avx512_bf16_supported() or torch.cpu._is_amx_tile_supported())


def update_samples_per_s(mixed: bool, obs_dim: int, act_dim: int, hidden_dims: tuple[int, ...],
                         batch: int, repeats: int = 3, critic_hidden_dims: tuple[int, ...] | None = None) -> float:
    """Samples/s of an actor and a critic MLP of the update's shapes (the critic's hidden layers
    the actor's unless given), forward and backward on one mini-batch of `batch` rows, with or
    without bf16 autocast (CPU)."""
    def mlp(hidden: tuple[int, ...], out: int) -> torch.nn.Sequential:
        dims, layers = (obs_dim, *hidden), []
        for a, b in zip(dims[:-1], dims[1:]):
            layers += [torch.nn.Linear(a, b), torch.nn.ELU()]
        return torch.nn.Sequential(*layers, torch.nn.Linear(dims[-1], out))

    gen = torch.Generator().manual_seed(0)
    nets = [mlp(hidden_dims, act_dim), mlp(critic_hidden_dims or hidden_dims, 1)]
    x = torch.randn(batch, obs_dim, generator=gen)

    def once():
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=mixed):
            loss = sum(net(x).float().square().mean() for net in nets)
        loss.backward()

    once()  # warm-up: kernels and buffers
    t0 = time.perf_counter()
    for _ in range(repeats):
        once()
    return repeats * batch / (time.perf_counter() - t0)


def choose_precision(requested: str, device: str | torch.device, obs_dim: int, act_dim: int,
                     hidden_dims: tuple[int, ...], batch: int,
                     critic_hidden_dims: tuple[int, ...] | None = None) -> PrecisionChoice:
    """The update's precision for `requested` ("auto", "true" or "false") on `device`; `batch` is
    the rows of one mini-batch (after symmetry augmentation)."""
    device = torch.device(device)
    if device.type == "cuda":
        name = torch.cuda.get_device_name(device)
        if requested != "auto":
            return PrecisionChoice(requested == "true", f"update in {_name(requested == 'true')}: as asked", name)
        native = torch.cuda.is_bf16_supported()
        return PrecisionChoice(native, f"update in {_name(native)}: {name} "
                                       f"{'supports' if native else 'has no'} bf16", name)
    capability = torch.backends.cpu.get_cpu_capability()
    if requested != "auto":
        return PrecisionChoice(requested == "true", f"update in {_name(requested == 'true')}: as asked", capability)
    if not cpu_has_native_bf16(capability):
        return PrecisionChoice(False, f"update in fp32: this CPU has no native bf16 ({capability})", capability)
    fp32 = update_samples_per_s(False, obs_dim, act_dim, hidden_dims, batch, critic_hidden_dims=critic_hidden_dims)
    bf16 = update_samples_per_s(True, obs_dim, act_dim, hidden_dims, batch, critic_hidden_dims=critic_hidden_dims)
    faster = bf16 >= _MIN_SPEEDUP * fp32
    why = (f"native bf16 ({capability}) is {bf16 / fp32:.1f}x fp32 here" if faster else
           f"native bf16 ({capability}) is only {bf16 / fp32:.2f}x fp32 here")
    return PrecisionChoice(faster, f"update in {_name(faster)}: {why}", capability, fp32, bf16)


def _name(mixed: bool) -> str:
    return "bf16" if mixed else "fp32"
