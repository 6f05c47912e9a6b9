"""What makes the agents differ: the config picks each part, and each exploration reward
computes what its paper says (FOCUS, APT, Plan2Explore), on small agents and random states."""

import pytest
import torch
from synthetic import batch, spaces

from focus.agents import load_agent_config, make_agent
from focus.agents.decoders import ImageDecoder
from focus.agents.entropy import pbe_reward_bruteforce
from focus.agents.exploration import DeterEntropy, Disagreement, ObjectEntropy
from focus.agents.object_model import ObjectModel
from focus.errors import ConfigError
from focus.nets.rssm import State


def _agent(name, objects=2, **overrides):
    torch.manual_seed(0)
    obs, act = spaces(objects)
    return make_agent(name, obs, act, load_agent_config(name, "small", overrides))


def _imagined(agent, steps=6, batch_size=5, seed=0):
    """A random imagined trajectory: states (H+1, N, ...), their features, actions."""
    rssm = agent.wm.rssm
    gen = torch.Generator().manual_seed(seed)
    deter = torch.randn(steps, batch_size, rssm.deter_size, generator=gen)
    logits = torch.randn(steps, batch_size, rssm.stoch_size, rssm.classes, generator=gen)
    index = torch.randint(rssm.classes, (steps, batch_size, rssm.stoch_size), generator=gen)
    stoch = torch.nn.functional.one_hot(index, rssm.classes).float()
    states = State(deter, stoch, logits)
    actions = torch.rand(steps - 1, batch_size, agent.action_dim, generator=gen) * 2 - 1
    return states.feature(), states, actions


@pytest.mark.parametrize(
    ("name", "decoder", "exploration"),
    [
        ("focus", ObjectModel, ObjectEntropy),
        ("dreamer", ImageDecoder, type(None)),
        ("p2e", ImageDecoder, Disagreement),
        ("apt", ImageDecoder, DeterEntropy),
    ],
)
def test_config_picks_the_parts(name, decoder, exploration):
    agent = _agent(name)
    assert type(agent.wm.decoder) is decoder
    assert type(agent.exploration) is exploration
    assert (agent.expl is None) == (name == "dreamer")


def test_object_entropy_without_the_object_model_is_a_config_error():
    with pytest.raises(ConfigError, match=r"pbe_objects .* needs world_model: focus"):
        load_agent_config("focus", "small", {"world_model": "dreamer"})
    with pytest.raises(ConfigError, match="got world_model: dreamer"):
        load_agent_config("dreamer", "small", {"exploration": {"kind": "pbe_objects"}})


def test_focus_reward_sums_the_object_slots_entropy_without_the_background():
    agent = _agent("focus", objects=2)  # slots 0, 1 and the background 2
    features, states, actions = _imagined(agent)
    got = agent.exploration.reward(features, states, actions)
    k = agent.cfg.exploration.k
    with torch.no_grad():
        latents = agent.wm.decoder.latents(features).reshape(-1, 3, agent.cfg.objects.latent)
    per_slot = [pbe_reward_bruteforce(latents[:, i], k).reshape(got.shape) for i in range(3)]
    torch.testing.assert_close(got, per_slot[0] + per_slot[1])
    assert (per_slot[2] > 0.01).all()  # so including the background would have shown


def test_apt_reward_depends_only_on_the_deterministic_state():
    agent = _agent("apt")
    features, states, actions = _imagined(agent, seed=0)
    got = agent.exploration.reward(features, states, actions)
    expected = pbe_reward_bruteforce(states.deter.reshape(-1, states.deter.shape[-1]), 12)
    torch.testing.assert_close(got, expected.reshape(got.shape))
    _, other, other_actions = _imagined(agent, seed=1)
    same_deter = State(states.deter, other.stoch, other.logits)
    again = agent.exploration.reward(same_deter.feature(), same_deter, other_actions)
    torch.testing.assert_close(again, got, rtol=0, atol=0)
    spread = State(states.deter * 2.0, states.stoch, states.logits)
    assert (agent.exploration.reward(features, spread, actions) > got).all()


def test_p2e_disagreement_is_zero_for_identical_members_and_its_loss_falls():
    agent = _agent("p2e")
    features, states, actions = _imagined(agent)
    reward = agent.exploration.reward(features, states, actions)
    assert (reward[0] == 0).all() and (reward[1:] > 0).all()
    ensemble = agent.exploration.ensemble
    with torch.no_grad():
        for param in ensemble.parameters():
            param.copy_(param[:1].expand_as(param))
    assert (agent.exploration.reward(features, states, actions) == 0).all()

    agent = _agent("p2e")
    data = agent.batch_tensors(batch(4, 8, 2))
    with torch.no_grad():
        post, _, embed = agent.wm.observe(data)
    losses = [float(agent.exploration.learn(post, embed, data)["ensemble_loss"]) for _ in range(30)]
    assert losses[-1] < 0.5 * losses[0], losses
