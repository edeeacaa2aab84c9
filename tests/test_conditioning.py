"""The task-conditioning core (``lotus.rl.conditioning.TaskConditioning``) both agents own: one
object answers for the encoder and the add-on to the agent and to its algorithm, it is built
with the agent (no add-on is set afterwards), and the agents' state_dict keys do not see it."""

from __future__ import annotations

import pytest
import torch

from lotus.rl.conditioning import TaskConditioning
from test_policy import trainer


@pytest.mark.parametrize(("algo", "env_name"), [("ppo", "letterworld"), ("sac", "zones")])
@pytest.mark.parametrize("encoder", ["lotus", "rgtn"])
def test_both_algorithms_reach_the_addon_through_their_agents_core(algo, env_name, encoder):
    _, algorithm = trainer(algo, env_name, encoder)
    agent = algorithm.policy
    core = agent.conditioning
    assert isinstance(core, TaskConditioning) and algorithm.conditioning is core
    assert core.encoder is agent.encoder and agent.addon is core.addon
    assert (core.addon is None) == (encoder == "rgtn")
    with pytest.raises(AttributeError):  # the add-on comes with the constructor only
        agent.addon = None
    # A plain object: the agent's keys are its modules' (old checkpoints load), and the
    # add-on's module is the agent's ``representation`` exactly when there is an add-on.
    keys = agent.state_dict().keys()
    assert not any(k.startswith("conditioning") for k in keys)
    assert any(k.startswith("representation.") for k in keys) == (core.addon is not None)
    assert algorithm.generators().keys() == core.generators().keys()
    algorithm.reset(seed=0)  # a checkpoint holds the current observation
    state = algorithm.state_dict()["representation_state"]
    assert state.keys() == core.state_dict().keys()
    assert core.addon is not None or state == {}


def test_without_an_addon_the_core_is_the_encoder_itself():
    class Encoder(torch.nn.Module):
        output_dim = 3

        def __init__(self) -> None:
            super().__init__()
            self.w = torch.nn.Parameter(torch.ones(3))

        def encode_ids(self, ids, device):
            return self.w * torch.as_tensor(ids, dtype=torch.float32, device=device)[:, None]

    enc = Encoder()
    core = TaskConditioning(enc)
    mean = core.embed([1, 2], torch.device("cpu"))
    assert torch.equal(mean, torch.tensor([[1.0] * 3, [2.0] * 3]))
    assert core.rollout_embedding(mean, None, None) == (mean, {})
    assert core.update_embedding(mean, {}) is mean and core.eval_embedding(mean) is mean
    params = [enc.w]
    assert core.optimizer_groups(params, 1e-3) is params and core.clip_groups(params) == [params]
    assert core.addon_parameters() == [] and core.generators() == {} and core.pop_stats() == {}
    assert core.state_dict() == {}
    core.load_state_dict({"anything": 1})  # ignored without an add-on


def test_the_addons_loss_statistics_leave_with_its_terms_and_the_core_averages_them():
    class Addon:
        """The least of an add-on ``TaskConditioning.loss`` / ``pop_stats`` call."""

        def __init__(self) -> None:
            self.calls = 0

        def loss(self, batch):
            self.calls += 1
            return {"rep_x": torch.tensor(2.0 * self.calls)}, {"x_loss": float(self.calls)}

        def stats(self):
            return {"task_std_mean": 0.5}

    class Encoder(torch.nn.Module):
        output_dim = 1

    core = TaskConditioning(Encoder(), Addon())
    assert core.loss(None) == {"rep_x": torch.tensor(2.0)}
    core.loss(None)
    # The mean over the calls since the last pop, then the add-on's state statistics.
    assert list(core.pop_stats().items()) == [("x_loss", 1.5), ("task_std_mean", 0.5)]
    assert core.pop_stats() == {"task_std_mean": 0.5}  # nothing since
