"""BSMs encoded ahead for a whole schedule plan (BsmSender.on_plan) are the bytes the sender would encode
at each BSM's instant: with SUMO steps shorter than the BSM period too, where SUMO moves the vehicles on
between the plan and its later instants (the schedule's own path: the engine's plans declined, as
tests/integration/test_planned_bsms.py compares those with it)."""

import pytest

from desim.config import load_scenario
from desim.experiment.run import run_one
from desim.net.senders import bsm
from desim.net.senders.planned_bsm import PlannedBsms


def sent_bsms(tmp_path, monkeypatch, name: str, step_s: float, planned: bool) -> list[tuple[int, bytes]]:
    """(msg_id, payload) of every BSM of a short intersection run (vehicles braking for the stop)."""
    sent, real = [], bsm.Outgoing

    def recording(message, *args):
        sent.append((message.msg_id, message.payload))
        return real(message, *args)

    monkeypatch.setattr(bsm, "Outgoing", recording)
    monkeypatch.setattr(PlannedBsms, "engine", lambda self: None)
    if not planned:
        monkeypatch.setattr(bsm.BsmSender, "_planned_payload", lambda *args: None)
    overrides = [
        "simulation.duration_s=40",
        f"simulation.step_length_s={step_s}",
        "roles.connected_share=0.3",
    ]
    config, _ = load_scenario("intersection/setting1", overrides)
    run_one(config, tmp_path / name)
    monkeypatch.undo()
    return sent


@pytest.mark.parametrize("step_s", [0.1, 0.05])
def test_planned_bsms_are_the_bytes_encoded_at_their_instant(tmp_path, monkeypatch, step_s):
    planned = sent_bsms(tmp_path, monkeypatch, "planned", step_s, planned=True)
    direct = sent_bsms(tmp_path, monkeypatch, "direct", step_s, planned=False)
    assert len(planned) > 100 and planned == direct
