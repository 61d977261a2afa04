"""Nothing untrusted executed (issue #23, point 6, RL part): loading a policy unpickles it,
so a policy from outside the package needs an explicit opt-in, a shipped one must match
its pinned hashes, and every file of the policy that acted is recorded."""

from __future__ import annotations

import pickle
import shutil

import pytest

pytest.importorskip("stable_baselines3", reason="the rl extra is not installed")

import controllers.rl as rl


class _Plant:
    """Unpickling it creates a marker file: the proof that a pickle ran code."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _copy_shipped(dst):
    shutil.copytree(rl.POLICIES / "sac", dst)
    return dst


def test_a_hostile_pickle_outside_the_package_does_not_run_without_opt_in(tmp_path, monkeypatch):
    monkeypatch.delenv("AUV_GYM_TRUST_POLICIES", raising=False)
    folder = _copy_shipped(tmp_path / "sac")
    (folder / "SHA256SUMS").unlink()
    marker = tmp_path / "executed"
    (folder / "vecnormalize.pkl").write_bytes(pickle.dumps(_Plant(marker)))
    with pytest.raises(PermissionError, match="unpickles its files"):
        rl.RLController("sac", folder=folder)
    assert not marker.exists()


def test_a_shipped_policy_must_match_its_pinned_hashes(tmp_path, monkeypatch):
    """The shifted statistics that once changed a run from 0.0025 to 0.506 m under the same
    recorded policy hash are now refused (every file is pinned and recorded)."""
    folder = _copy_shipped(tmp_path / "sac")
    monkeypatch.setattr(rl, "POLICIES", tmp_path)  # the copy stands for the shipped one
    rl.RLController("sac", folder=folder)  # as shipped: loads
    with (folder / "vecnormalize.pkl").open("ab") as fh:
        fh.write(b"\0")
    with pytest.raises(ValueError, match=r"vecnormalize\.pkl changed"):
        rl.RLController("sac", folder=folder)


def test_every_file_of_the_policy_is_hashed():
    controller = rl.RLController("sac")
    assert set(controller.policy_files) == {"policy.zip", "vecnormalize.pkl", "train.json"}
    assert controller.policy_sha256 == controller.policy_files["policy.zip"][:16]


def _hostile_policy(folder):
    """A policy folder whose vecnormalize.pkl runs code when unpickled (it writes a file)."""
    import pickle

    folder.mkdir(parents=True)
    marker = folder.parent / "pwned"

    class Payload:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    (folder / "vecnormalize.pkl").write_bytes(pickle.dumps(Payload()))
    (folder / "policy.zip").write_bytes(b"PK\x05\x06" + bytes(18))
    (folder / "train.json").write_text('{"algo": "ppo", "timesteps": 1}')
    return marker


def test_rl_validation_does_not_unpickle_a_study_folder_without_the_opt_in(tmp_path):
    # the attack of issue #37: `study rl-validation DIR` called pickle.load directly
    from benchmarks.studies import rl_validation

    marker = _hostile_policy(tmp_path / "evil")
    with pytest.raises(SystemExit) as stop:
        rl_validation.main([str(tmp_path / "evil")])
    assert stop.value.code == 2 and not marker.exists()


def test_rl_seeds_no_longer_grants_trust_itself(tmp_path, monkeypatch):
    # the attack of issue #37: `study rl-seeds` forced AUV_GYM_TRUST_POLICIES=1
    from benchmarks.studies import rl_seeds

    monkeypatch.delenv("AUV_GYM_TRUST_POLICIES", raising=False)
    marker = _hostile_policy(tmp_path / "policies" / "ppo-seed0")
    with pytest.raises(SystemExit) as stop:
        rl_seeds.main(
            [str(tmp_path / "policies"), "--families", "ppo", "--out", str(tmp_path / "o")]
        )
    assert stop.value.code == 2 and not marker.exists()
    with rl_seeds._policies_from(tmp_path / "policies"):
        import os

        assert os.environ.get("AUV_GYM_TRUST_POLICIES") is None
