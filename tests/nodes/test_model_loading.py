"""A detector node with a tampered model exits in one line and unpickles nothing."""

from pathlib import Path
import subprocess
import sys

from swift_fdi.learn.artifacts import (
    save_models,
)

BIN = Path(sys.executable).parent


def test_a_detector_node_with_a_tampered_model_exits_in_one_line(tmp_path, models):
    out = save_models(models[0], tmp_path / 'm', {'sample_rate_hz': 50.0})
    with open(out / 'elevator.posterior.npz', 'ab') as f:
        f.write(b'\0')
    r = subprocess.run(
        [str(BIN / 'svm_detector'), '--ros-args', '-p', f'model_dir:={out}'],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1].startswith('error: ') and 'sha256' in r.stderr


def test_a_node_given_models_of_other_features_exits_in_one_line(tmp_path, models):
    """Residual models (the estimator's innovations) in a detector left at features:=imu, and
    IMU models in an isolator set to features:=innovation: each says which in one line."""
    res = save_models(models[0], tmp_path / 'r', {'sample_rate_hz': 50.0}, 'innovation')
    imu = save_models(models[0], tmp_path / 'i', {'sample_rate_hz': 50.0})
    for exe, args, want in (
        ('svm_detector', ['-p', f'model_dir:={res}'], 'features:=imu'),
        ('fault_isolator', ['-p', f'model_dir:={imu}', '-p', 'features:=innovation'], 'imu'),
    ):
        r = subprocess.run(
            [str(BIN / exe), '--ros-args', *args], capture_output=True, text=True, timeout=60
        )
        last = r.stderr.strip().splitlines()[-1]
        assert r.returncode == 2 and last.startswith('error: '), r.stderr
        assert want in last and 'classify' in last, last
