"""What overlap rests on: background jobs that hand back results and errors as inline ones
do, and acting networks that keep their weights and their random draws apart from the
learner's until told to take the agent's."""

import threading

import numpy as np
import pytest
import torch
from synthetic import batch, spaces

from focus.agents import load_agent_config, make_agent
from focus.runner.background import Background

OBS = ("rgb", "depth", "segmentation", "proprio")


@pytest.mark.parametrize("threaded", [False, True])
def test_a_job_hands_back_its_result_and_its_error(threaded):
    job = Background("job", threaded)
    job.start(lambda a, b: (a + b, threading.current_thread().name), 2, 3)
    with pytest.raises(RuntimeError, match="already pending"):
        job.start(lambda: None)
    total, thread = job.result()
    assert total == 5 and thread.startswith("job") == threaded
    assert not job.pending and job.result() is None
    with pytest.raises(ZeroDivisionError):  # inline at once; threaded from result()
        job.start(lambda: 1 / 0)
        job.result()
    assert not job.pending
    job.close()


def test_acting_copy_keeps_its_weights_and_draws_until_it_takes_the_agents():
    torch.manual_seed(0)
    obs_space, act_space = spaces(1)
    agent = make_agent("focus", obs_space, act_space, load_agent_config("focus", "small"))
    data = batch(2, 4, 1)
    obs = {k: data[k][:, 0] for k in OBS}
    copy = agent.nets.copy()

    def act(nets, seed):
        return nets.policy(obs, None, "explore", torch.Generator().manual_seed(seed))[0]

    before = act(copy, 1)
    torch.manual_seed(123)  # what the learner draws does not move the copy's samples
    np.testing.assert_array_equal(act(copy, 1), before)
    assert not np.array_equal(act(copy, 2), before)
    agent.update(data)
    np.testing.assert_array_equal(act(copy, 1), before)  # the update left the copy alone
    assert not np.array_equal(act(agent.nets, 1), before)
    copy.copy_from(agent.nets)
    np.testing.assert_array_equal(act(copy, 1), act(agent.nets, 1))
    assert all(not p.requires_grad for p in copy.parameters())
