# SPDX-License-Identifier: Apache-2.0
"""Bags written by BagWriter: readable by rosbags and by mcap; bad bags refused."""

from __future__ import annotations

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

from vbs_ros.bag.reader import deserialize_all, open_bag, topic_counts
from vbs_ros.bag.writer import BagWriter, project_typestore
from vbs_ros.errors import BagError

STORE = get_typestore(Stores.ROS2_JAZZY)
FLOAT64 = 'std_msgs/msg/Float64'


def cdr_float(value: float) -> bytes:
    return bytes(STORE.serialize_cdr(STORE.types[FLOAT64](data=value), FLOAT64))


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_values_round_trip_and_metadata_is_jazzy(tmp_path, storage):
    project = project_typestore()
    state_type = 'vbs_interfaces/msg/VehicleState'
    state = project.types[state_type]
    header = project.types['std_msgs/msg/Header']
    stamp = project.types['builtin_interfaces/msg/Time']
    path = tmp_path / 'run'
    with BagWriter(path, {'/vbs/depth': FLOAT64, '/vbs/state': state_type},
                   storage=storage) as bag:
        for k in range(50):
            bag.write('/vbs/depth', 1_000 + k, cdr_float(0.5 * k))
            msg = state(header=header(stamp=stamp(sec=k, nanosec=0), frame_id='odom'), step=k,
                        theta_rad=0.01 * k, w_mps=0.4, q_radps=0.0, z_m=0.5 * k,
                        dw1_n=50.0, dw2_n=-50.0, water_density_kg_m3=1025.0,
                        weight_dropped=False, sensor_valid=True)
            bag.write('/vbs/state', 1_000 + k, bytes(project.serialize_cdr(msg, state_type)))
    assert bag.counts == {'/vbs/depth': 50, '/vbs/state': 50}

    info = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == storage
    assert info['message_count'] == 100
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert topics['/vbs/state']['topic_metadata']['type'] == state_type
    assert topics['/vbs/state']['topic_metadata']['serialization_format'] == 'cdr'
    assert topics['/vbs/state']['message_count'] == 50
    offered = topics['/vbs/depth']['topic_metadata']['offered_qos_profiles']
    assert offered[0]['reliability'] == 'reliable'

    with open_bag(path) as reader:  # the definitions come from the bag: no vbs_interfaces
        got = deserialize_all(reader, ['/vbs/depth', '/vbs/state'])
    assert [m.data for m in got['/vbs/depth']] == [0.5 * k for k in range(50)]
    assert [m.step for m in got['/vbs/state']] == list(range(50))
    assert got['/vbs/state'][7].theta_rad == 0.07


def test_mcap_package_reads_the_same_messages(tmp_path):
    path = tmp_path / 'run'
    with BagWriter(path, {'/a': FLOAT64}) as bag:
        for k in range(20):
            bag.write('/a', k, cdr_float(float(k)))
    with (path / 'run.mcap').open('rb') as stream:
        reader = make_reader(stream)
        messages = list(reader.iter_messages())
        summary = reader.get_summary()
    assert len(messages) == 20
    assert {channel.topic for channel in summary.channels.values()} == {'/a'}
    assert messages[3][2].data == cdr_float(3.0)
    assert messages[3][1].message_encoding == 'cdr'


def test_bad_bags_are_refused_with_the_reason(tmp_path):
    with pytest.raises(BagError, match='no such bag'):
        topic_counts(tmp_path / 'nothing')
    (tmp_path / 'file.txt').write_text('hello')
    with pytest.raises(BagError, match='not a rosbag2 bag'):
        topic_counts(tmp_path / 'file.txt')
    empty = tmp_path / 'empty'
    empty.mkdir()
    with pytest.raises(BagError, match=r'not a rosbag2 bag \(no \.mcap or \.db3 file in it\)'):
        topic_counts(empty)
    garbage = tmp_path / 'garbage'
    garbage.mkdir()
    (garbage / 'garbage.db3').write_bytes(b'\x00' * 100)
    (garbage / 'metadata.yaml').write_text(
        'rosbag2_bagfile_information: {storage_identifier: sqlite3, relative_file_paths: '
        '[garbage.db3]}\n')
    with pytest.raises(BagError, match='cannot read the bag'):
        topic_counts(garbage)
    with pytest.raises(BagError, match='exists already'):
        BagWriter(garbage, {'/a': FLOAT64})


def test_an_estimate_from_before_the_leak_states_reads_with_nan_for_them():
    from types import SimpleNamespace

    from vbs_ros.bag.analysis import _estimation_row
    from vbs_ros.estimation.columns import ESTIMATION_COLUMNS

    old = SimpleNamespace(step=3, depth_meas_m=1.0, pitch_meas_rad=0.0,
                          pitch_rate_meas_radps=0.0, tank_meas_n=(0.5, -0.5),
                          heave_accel_meas_mps2=-9.81, theta_rad=0.0, w_mps=0.1, q_radps=0.0,
                          z_m=1.0, dw1_n=0.5, dw2_n=-0.5, force_n=2.0, moment_n_m=0.0,
                          accel_bias_mps2=0.01, sd=tuple(float(i) for i in range(9)))
    row = dict(zip(ESTIMATION_COLUMNS, _estimation_row(old, 0.1), strict=True))
    assert row['t_s'] == pytest.approx(0.3) and row['force_est'] == 2.0
    assert row['accel_bias_sd'] == 8.0
    for name in ('leak1_est', 'leak2_est', 'leak1_sd', 'leak2_sd'):
        assert row[name] != row[name], name  # NaN
