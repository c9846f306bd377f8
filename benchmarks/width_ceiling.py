"""How fast can 64-wide per-entity layers train on this CPU at all? The ceiling under DAIR's FLOP efficiency, as JSON.

Issue 11 asks for DAIR's gradient step at the FLOP efficiency (GFLOP/s) of stock SB3 SAC+MLP ``[256]^3``. This
benchmark takes SB3, the env, HER, attention and DAIR out of the picture and times bare training steps (forward,
backward, fused Adam) of plain networks with the shapes of the two sides, interleaved in one run:

* ``mlp256``: a ``[256]^3`` ReLU MLP on a batch of 256 rows (the SAC+MLP networks' shape);
* ``stacked64``: a 3-layer 64-wide ReLU MLP with ``stacks`` independent weight sets (DAIR's heads: 2 agents x 2 twin
  critics) applied to ``256 x entities`` rows each through one batched matmul per layer, i.e. DAIR's entity encoders
  with nothing else (no attention, no LayerNorm, no squashing, no losses);
* ``stacked64_layernorm``: the same with a LayerNorm after every hidden layer.

If even ``stacked64`` stays below ``mlp256``'s GFLOP/s, no implementation built of eager PyTorch ops at these widths
can reach the issue's efficiency target: DAIR does strictly more elementwise work per matmul FLOP than these bare
layers. FLOPs are the matmul FLOPs counted by ``torch.utils.flop_counter`` (as in ``train_speed.py``).

    python benchmarks/width_ceiling.py                      # 1 and 2 threads
    python benchmarks/width_ceiling.py --output benchmarks/results/width_ceiling.json
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import torch as th
from json_report import print_and_write
from torch import nn
from torch.utils.flop_counter import FlopCounterMode

from sb3_dair.common import create_stacked_mlp


def mlp_step(batch: int, n_inputs: int, width: int) -> Callable[[], None]:
    """One training step of a ``[width]^3`` MLP on random data."""
    net = nn.Sequential(
        nn.Linear(n_inputs, width), nn.ReLU(), nn.Linear(width, width), nn.ReLU(),
        nn.Linear(width, width), nn.ReLU(), nn.Linear(width, 1),
    )  # fmt: skip
    return _training_step(net, th.randn(batch, n_inputs))


def stacked_step(stacks: int, rows: int, n_inputs: int, width: int, layer_norm: bool) -> Callable[[], None]:
    """One training step of ``stacks`` independent 3-layer MLPs (one batched matmul per layer) on ``rows`` rows each."""
    layers = create_stacked_mlp(stacks, n_inputs, 1, [width] * 3)
    if layer_norm:
        layers = _with_layer_norm(layers, width)
    return _training_step(layers, th.randn(stacks, rows, n_inputs))


def _with_layer_norm(layers: nn.Module, width: int) -> nn.Module:
    modules: list[nn.Module] = []
    for module in layers:
        modules.append(module)
        if isinstance(module, nn.ReLU):
            modules.append(nn.LayerNorm(width))
    return nn.Sequential(*modules)


def _training_step(net: nn.Module, inputs: th.Tensor) -> Callable[[], None]:
    optimizer = th.optim.Adam(net.parameters(), lr=1e-4, fused=True)

    def step() -> None:
        loss = net(inputs).square().mean()
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()

    return step


def matmul_flops(step: Callable[[], None]) -> int:
    """Matmul FLOPs of one call of ``step`` (after one warm-up call)."""
    step()
    with FlopCounterMode(display=False) as counter:
        step()
    return counter.get_total_flops()


def measure(threads: int, args: argparse.Namespace) -> dict[str, Any]:
    """ms, GFLOP and GFLOP/s per training step of each network with ``threads`` torch threads, and each network's
    GFLOP/s over the ``[256]^3`` MLP's."""
    th.set_num_threads(threads)
    rows, width = args.batch_size * args.entities, args.width
    steps = {
        "mlp256": mlp_step(args.batch_size, args.n_inputs, 256),
        f"stacked{width}": stacked_step(args.stacks, rows, args.entity_inputs, width, layer_norm=False),
        f"stacked{width}_layernorm": stacked_step(args.stacks, rows, args.entity_inputs, width, layer_norm=True),
    }
    flops = {name: matmul_flops(step) for name, step in steps.items()}
    times: dict[str, list[float]] = {name: [] for name in steps}
    for _ in range(args.repeats):  # interleaved, so that load from other processes hits every network alike
        for name, step in steps.items():
            start = time.perf_counter()
            for _ in range(args.steps):
                step()
            times[name].append((time.perf_counter() - start) / args.steps * 1e3)
    row: dict[str, Any] = {}
    for name in steps:
        ms = min(times[name])
        row[name] = {
            "ms_per_step": round(ms, 3),
            "gflop_per_step": round(flops[name] / 1e9, 4),
            "gflops_per_s": round(flops[name] / ms / 1e6, 1),
        }
    for name in steps:
        row[name]["efficiency_vs_mlp256"] = round(row[name]["gflops_per_s"] / row["mlp256"]["gflops_per_s"], 3)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-threads", type=int, nargs="+", default=[1, 2], help="torch thread counts")
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument(
        "--n-inputs", type=int, default=24, help="MLP input width (2-disc point task: 20 observation + 4 action)"
    )
    parser.add_argument("--stacks", type=int, default=4, help="independent weight sets (agents x twin critics)")
    parser.add_argument("--entities", type=int, default=4, help="entities per observation (2 robots + 2 discs)")
    parser.add_argument(
        "--entity-inputs", type=int, default=6, help="features per entity token (a disc: state, position, goal)"
    )
    parser.add_argument("--width", type=int, default=64, help="encoder width (CPU preset: 64)")
    parser.add_argument("--steps", type=int, default=50, help="timed steps per round")
    parser.add_argument("--repeats", type=int, default=5, help="interleaved rounds; the best is reported")
    parser.add_argument("--output", help="also write the JSON report to this file")
    args = parser.parse_args()
    for name in ("batch_size", "n_inputs", "stacks", "entities", "entity_inputs", "width", "steps", "repeats"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    if min(args.num_threads) < 1:
        parser.error(f"--num-threads must be >= 1, got {args.num_threads}")
    report = {
        "settings": {k: v for k, v in vars(args).items() if k != "output"},
        "results": {f"threads={threads}": measure(threads, args) for threads in args.num_threads},
    }
    print_and_write(report, args.output)


if __name__ == "__main__":
    main()
