# SPDX-License-Identifier: Apache-2.0
"""``vbs bench``: the speed figures, measured in one run on this machine.

- ``plant_step_us``: one RK4 step of the nonlinear plant;
- ``offline_rtf``, ``offline_rtf_median``: the DE1 mission through the core alone, sim
  time over wall time, the best and the median of five runs;
- ``ros_rtf``, ``ros_step_us``: the same mission through the four nodes in one
  process, lockstep (wall time per control step), the best of three runs;
- ``ros_rtf_recording``, ``ros_step_us_recording``: the same with the recorder (the runs
  with and without it alternate); ``recording_slowdown = 1 - ros_rtf_recording / ros_rtf``
  (the bag's MCAP chunk compression: ``--compression``, default zstd; ``bag_mb``: the size
  of the best recorded run's bag, MB); with ``--compare-compression`` instead, the recorded
  runs alternate between none, zstd and lz4: ``ros_rtf_recording_<c>``,
  ``recording_slowdown_<c>``, ``bag_mb_<c>``;
- ``floor_step_us``, ``floor_step_us_recording``: the contract's own floor of one
  lockstep step, without and with a raw recorder on every topic (the contract's topics,
  types, QoS and subscriptions, pre-built messages passed on along the chain, nothing
  else; :mod:`vbs_ros.bench.floor`), the best of three runs alternating with the above;
  ``overhead_ratio = ros_step_us / floor_step_us``, and ``overhead_ratio_recording``
  (against the first recorded variant) the same with recording: what the nodes' own work
  costs over the contract;
- ``floor_hop_us``: one message hop between two bare rclpy nodes on the same
  executor; ``hops_per_step``: the message hops in series in one lockstep step
  (state -> supervisor -> directive -> controller -> demand -> driver -> report -> sim);
  ``hop_overhead_ratio = ros_step_us / (hops_per_step x floor_hop_us)``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from vbs_ros.cli.common import (
    add_compression_argument,
    add_config_arguments,
    compression_from_args,
    config_from_args,
    print_json,
)

#: Messages in series in one lockstep step (see the module docstring).
HOPS_PER_STEP = 4

#: Lockstep steps of each floor measurement (about a second each).
FLOOR_STEPS = 3000

#: Offline missions flown (0.5 s each): the best and the median are reported.
OFFLINE_REPEATS = 5

#: Missions through the nodes, with and without recording (15 to 20 s each): the best counts.
ROS_REPEATS = 3


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        'bench', help='measure the speed figures (plant step, offline and ROS missions)',
        description=__doc__.split('\n\n', 1)[1] if __doc__ else None,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config_arguments(parser)
    parser.add_argument('--json', action='store_true', help='machine-readable output')
    parser.add_argument('--no-ros', action='store_true', help='only the ROS-free figures')
    add_compression_argument(parser)
    parser.add_argument('--compare-compression', action='store_true',
                        help='recorded runs with each compression, alternating')
    parser.add_argument('--foxglove', action='store_true',
                        help='also measure the Foxglove bridge, without and with a client')
    parser.set_defaults(func=run)


def _fly_with_client(system) -> object:
    """Fly the mission with one protocol client subscribed to every topic of the bridge."""
    import subprocess
    client = subprocess.Popen(
        [sys.executable, '-m', 'vbs_ros.harness.foxglove_client',
         f'ws://127.0.0.1:{system.foxglove.port}', '--seconds', '3600'],
        stdout=subprocess.DEVNULL)
    try:
        system.spin_for(1.0)  # connected and subscribed (the bridge follows on its timer)
        while not system.foxglove.bridged_topics():
            system.spin_for(0.1)
        return system.fly()
    finally:
        client.kill()
        client.wait()


def _ros_figures(config, compression: str | None, foxglove: bool,
                 compare_compression: bool) -> dict[str, float]:
    from vbs_ros.bag.writer import COMPRESSIONS
    from vbs_ros.bench.floor import measure_floor_step_us
    from vbs_ros.bench.ros_hop import measure_hop_us
    from vbs_ros.harness.system import VbsSystem
    figures: dict[str, float] = {}
    recorded = [f'_recording_{c}' for c in COMPRESSIONS] if compare_compression else [
        '_recording']
    suffixes = ['', *recorded] + (['_foxglove', '_foxglove_client'] if foxglove else [])
    with tempfile.TemporaryDirectory(prefix='vbs_bench_') as tmp:
        # Interleaved, so that a slow spell of the machine falls on all alike.
        for repeat in range(ROS_REPEATS):
            for suffix in suffixes:
                bag = Path(tmp) / f'bag{repeat}{suffix}' if suffix in recorded else None
                compressed = suffix.rpartition('_')[2] if compare_compression and bag else (
                    compression)
                sys.stderr.write(f'bench: DE1 mission through the nodes'
                                 f'{suffix.replace("_", " ")} ({repeat + 1}/{ROS_REPEATS})\n')
                with VbsSystem(config, bag=bag, compression=compressed,
                               foxglove_port=0 if 'foxglove' in suffix else None) as system:
                    run = (_fly_with_client(system) if suffix == '_foxglove_client'
                           else system.fly())
                rtf = run.summary['real_time_factor']
                if rtf > figures.get(f'ros_rtf{suffix}', 0.0):
                    steps = len(run.trajectory['t_s'])
                    figures[f'ros_rtf{suffix}'] = rtf
                    figures[f'ros_step_us{suffix}'] = run.summary['wall_time_s'] / steps * 1e6
                    if bag is not None:
                        figures['bag_mb' + suffix[len('_recording'):]] = sum(
                            f.stat().st_size for f in bag.iterdir()) / 1e6
                if suffix in ('', recorded[0]):  # the floor alternates with the system
                    key = '_recording' if suffix else ''
                    sys.stderr.write(f'bench: the contract floor{key.replace("_", " ")}\n')
                    floor = measure_floor_step_us(
                        FLOOR_STEPS, recording=bool(suffix),
                        sensors_model=config.sensors.model).step_us
                    figures[f'floor_step_us{key}'] = min(
                        floor, figures.get(f'floor_step_us{key}', floor))
    sys.stderr.write('bench: bare rclpy ping-pong\n')
    figures['floor_hop_us'] = measure_hop_us()
    figures['hops_per_step'] = HOPS_PER_STEP
    figures['hop_overhead_ratio'] = figures['ros_step_us'] / (HOPS_PER_STEP
                                                             * figures['floor_hop_us'])
    figures['overhead_ratio'] = figures['ros_step_us'] / figures['floor_step_us']
    figures['overhead_ratio_recording'] = (figures[f'ros_step_us{recorded[0]}']
                                           / figures['floor_step_us_recording'])
    slowdowns = [(s, 'recording_slowdown' + s[len('_recording'):]) for s in recorded]
    slowdowns += [('_foxglove', 'foxglove_slowdown'),
                  ('_foxglove_client', 'foxglove_client_slowdown')]
    for suffix, key in slowdowns:
        if f'ros_rtf{suffix}' in figures:
            figures[key] = 1.0 - (figures[f'ros_rtf{suffix}'] / figures['ros_rtf'])
    return figures


def run(args: argparse.Namespace) -> int:
    from vbs_ros.bench.offline import offline_mission_benchmark
    from vbs_ros.bench.plant import plant_step_benchmark
    config = config_from_args(args)
    sys.stderr.write('bench: plant step\n')
    figures: dict[str, float] = {'plant_step_us': plant_step_benchmark(config)['plant_step_us']}
    sys.stderr.write(f'bench: DE1 mission offline, {OFFLINE_REPEATS} runs\n')
    offline = offline_mission_benchmark(config, repeats=OFFLINE_REPEATS)
    figures['offline_rtf'] = offline['offline_rtf']
    figures['offline_rtf_median'] = offline['median_rtf']
    figures['sim_time_s'] = offline['sim_time_s']
    if not args.no_ros:
        figures.update(_ros_figures(config, compression_from_args(args), args.foxglove,
                                    args.compare_compression))
    if args.json:
        print_json(figures)
    else:
        for key, value in figures.items():
            print(f'{key:24s} {value:12.3f}')
    return 0
