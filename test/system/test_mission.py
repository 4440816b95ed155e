# SPDX-License-Identifier: Apache-2.0
"""DE1 to 400 m and back through all the nodes in one process, recorded, then analysed.

One mission is flown for the whole module (about 25 s); each test checks one thing a
user relies on: the phases, the control figures, the same trajectory as the offline
core, and a bag (zstd chunks, the default) that holds every message published, readable by
rosbags, by mcap and by the TypeScript @mcap/core.
"""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import (
    assert_control_limits,
    assert_pump_commands_feasible,
    chunk_compressions,
    node_reader_available,
    read_with_node,
)
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from vbs_ros.bag.analysis import read_mission
from vbs_ros.config import load_config
from vbs_ros.harness.system import VbsSystem
from vbs_ros.nodes.topics import TOPICS
from vbs_ros.sim.offline import run_offline

pytestmark = pytest.mark.ros  # real DDS: needs rclpy and the built interfaces

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'de1.yaml'


@pytest.fixture(scope='module')
def flown(tmp_path_factory):
    config = load_config(CONFIG)
    bag = tmp_path_factory.mktemp('mission') / 'bag'
    with VbsSystem(config, bag=bag, log_level='warn') as system:
        run = system.fly(target_depth_m=400.0, hover_duration_s=600.0)
    offline = run_offline(config, target_depth_m=400.0, hover_duration_s=600.0)
    return config, run, offline


def test_phases_in_order_and_the_vehicle_surfaces(flown):
    _, run, _ = flown
    phases = [p['phase'] for p in run.summary['phases']]
    assert phases == ['SINK', 'COAST', 'HOVER', 'SURFACE', 'DONE']
    assert run.summary['completed']
    assert run.summary['final_depth_m'] <= 0.5


def test_control_figures_through_the_nodes(flown):
    _, run, _ = flown
    s = run.summary
    assert_control_limits(s)
    assert s['pump_speeds_feasible']
    assert_pump_commands_feasible(run.trajectory)


def test_same_depth_trajectory_as_the_offline_core(flown):
    _, run, offline = flown
    ros_z, off_z = run.trajectory['z_m'], offline.trajectory['z_m']
    assert len(ros_z) == len(off_z)
    assert np.max(np.abs(ros_z - off_z)) <= 1e-6
    assert list(run.trajectory['phase']) == list(offline.trajectory['phase'])
    assert run.summary['energy_wh'] == pytest.approx(offline.summary['energy_wh'], abs=1e-9)


def test_bag_holds_every_message_published(flown):
    _, run, _ = flown
    assert run.messages_recorded == run.messages_published
    steps = len(run.trajectory['t_s'])
    assert run.messages_published['/vbs/state'] >= steps
    assert set(run.messages_published) == {t.name for t in TOPICS}


def test_bag_metadata_is_what_jazzy_ros2_bag_info_expects(flown):
    _, run, _ = flown
    info = yaml.safe_load((run.bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == [f'{run.bag.name}.mcap']
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert set(topics) == {t.name for t in TOPICS}
    for topic in TOPICS:
        meta = topics[topic.name]['topic_metadata']
        assert meta['type'] == topic.msgtype
        assert meta['serialization_format'] == 'cdr'
        assert meta['offered_qos_profiles'][0]['reliability'] == 'reliable'
        assert meta['type_description_hash'].startswith('RIHS01_')
        assert topics[topic.name]['message_count'] == run.messages_published[topic.name]


def test_rosbags_and_mcap_read_the_same_counts_and_values(flown):
    _, run, _ = flown
    # A topic no message went out on (the estimate with ideal sensors) has none in the bag.
    published = {topic: n for topic, n in run.messages_published.items() if n}
    with (run.bag / f'{run.bag.name}.mcap').open('rb') as stream:
        mcap_counts = Counter(channel.topic for _, channel, _ in
                              make_reader(stream).iter_messages())
    assert dict(mcap_counts) == published

    depths = []
    with AnyReader([run.bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        counts = Counter(c.topic for c, _, _ in reader.messages())
        # The truth: /vbs/depth is the pressure sensor's with realistic sensors.
        wanted = [c for c in reader.connections if c.topic == '/vbs/state']
        for connection, _, raw in reader.messages(connections=wanted):
            depths.append(reader.deserialize(raw, connection.msgtype).z_m)
    assert dict(counts) == published
    z = run.trajectory['z_m']
    assert depths[:len(z)] == list(z)  # float64 round-trips to the bit


def test_the_bag_is_zstd_compressed_and_read_in_another_language(flown):
    _, run, _ = flown
    mcap_file = run.bag / f'{run.bag.name}.mcap'
    assert chunk_compressions(mcap_file) == {'zstd'}
    if not node_reader_available():
        pytest.skip('node or @mcap/core missing (make node-tools)')
    assert read_with_node(mcap_file)['counts'] == run.messages_published


def test_analysis_of_the_bag_gives_the_run_figures(flown):
    _, run, _ = flown
    analysed = read_mission(run.bag)
    for key in ('max_depth_m', 'final_depth_m', 'overshoot_m', 'steady_state_error_m',
                'max_heave_velocity_mps', 'max_abs_pitch_deg', 'energy_wh', 'sim_time_s',
                'time_to_target_s', 'phases'):
        assert analysed.summary[key] == run.summary[key], key
    assert not math.isnan(analysed.summary['steady_state_error_m'])
