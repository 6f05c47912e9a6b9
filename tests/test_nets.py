"""Building blocks: shapes, the RSSM's is_first reset, distributions, object-model losses."""

import math

import pytest
import torch
from torch.nn import functional as F

from focus.agents.config import load_agent_config
from focus.agents.object_model import ObjectModel, mask_loss, masked_recon_loss
from focus.agents.world_model import WorldModel
from focus.nets.dists import OneHotST, TruncNormalActor, categorical_kl
from focus.nets.layers import ConvDecoder, ConvEncoder
from focus.nets.rssm import RSSM


def test_encoder_decoder_shapes_at_paper_sizes():
    encoder = ConvEncoder(4, 48, (4, 4, 4, 4), 64)
    assert encoder.out_dim == 1536
    assert encoder(torch.zeros(2, 3, 4, 64, 64)).shape == (2, 3, 1536)
    decoder = ConvDecoder(1224, 4, 48, (5, 5, 6, 6))
    assert decoder.linear.out_features == 1536
    assert decoder(torch.zeros(2, 3, 1224)).shape == (2, 3, 4, 64, 64)
    channels = [m.out_channels for m in decoder.net if isinstance(m, torch.nn.ConvTranspose2d)]
    assert channels == [192, 96, 48, 4]


def test_rssm_shapes_and_is_first_reset():
    torch.manual_seed(0)
    rssm = RSSM(embed=10, action=4, deter=200, hidden=200, stoch=32, classes=32)
    assert rssm.feature_dim == 1224
    embed = torch.randn(3, 6, 10)
    action = torch.randn(3, 6, 4)
    first = torch.zeros(3, 6)
    first[:, 0] = 1
    post, _ = rssm.observe(embed, action, first, rssm.initial(3, torch.device("cpu")))
    assert post.deter.shape == (3, 6, 200) and post.stoch.shape == (3, 6, 32, 32)
    assert torch.allclose(post.stoch.sum(-1), torch.ones(3, 6, 32))
    # is_first makes the step ignore whatever state and action came before it.
    start = rssm.initial(3, torch.device("cpu"))
    garbage = start.map(lambda x: torch.randn_like(x) * 5)
    step_first = torch.ones(3)
    a = rssm.obs_step(start, torch.zeros(3, 4), embed[:, 0], step_first, sample=False)[0]
    b = rssm.obs_step(garbage, torch.randn(3, 4), embed[:, 0], step_first, sample=False)[0]
    torch.testing.assert_close(a.deter, b.deter)
    torch.testing.assert_close(a.logits, b.logits)
    c = rssm.obs_step(garbage, torch.randn(3, 4), embed[:, 0], torch.zeros(3), sample=False)[0]
    assert not torch.allclose(a.deter, c.deter)


def test_straight_through_one_hot_and_kl():
    logits = torch.randn(5, 32, 32, requires_grad=True)
    sample = OneHotST(logits).sample()
    values = sample.detach()
    assert torch.allclose(values, values.round(), atol=1e-6)
    assert torch.allclose(values.sum(-1), torch.ones(5, 32))
    (sample * torch.randn_like(sample)).sum().backward()
    assert logits.grad is not None and logits.grad.abs().sum() > 0
    assert categorical_kl(logits, logits).abs().max() < 1e-5
    p = torch.log(torch.tensor([[[0.5, 0.5]]]))
    q = torch.log(torch.tensor([[[0.9, 0.1]]]))
    expected = 0.5 * math.log(0.5 / 0.9) + 0.5 * math.log(0.5 / 0.1)
    assert categorical_kl(p, q).item() == pytest.approx(expected, rel=1e-5)


def test_actor_std_bounds_and_range():
    raw = torch.tensor([[50.0] * 4 + [-50.0] * 4, [0.0] * 4 + [50.0] * 4])
    dist = TruncNormalActor.from_raw(raw, min_std=0.1, max_std=1.0)
    assert dist.normal.stddev[0].min().item() == pytest.approx(0.1)
    assert dist.normal.stddev[1].max().item() == pytest.approx(1.0, abs=1e-4)
    samples = torch.stack([dist.rsample() for _ in range(200)])
    assert samples.abs().max() <= 1.0


@pytest.mark.parametrize("objects", [1, 2])
def test_object_model_shapes(objects):
    cfg = load_agent_config("focus", "small")
    model = ObjectModel(100, objects + 1, 4, cfg)
    latents = model.latents(torch.randn(2, 3, 100))
    assert latents.shape == (2, 3, objects + 1, cfg.objects.latent)
    rgbd, logits = model.decode(latents)
    assert rgbd.shape == (2, 3, objects + 1, 4, 64, 64)
    assert logits.shape == (2, 3, objects + 1, 64, 64)


@pytest.mark.parametrize(("name", "objects"), [("dreamer", 1), ("focus", 1), ("focus", 2)])
def test_world_model_loss_shapes(name, objects):
    from synthetic import batch

    cfg = load_agent_config(name, "small")
    wm = WorldModel(64, 25, objects, 4, cfg)
    data = {k: torch.as_tensor(v) for k, v in batch(2, 5, objects).items()}
    out = wm.loss(data)
    assert out.loss.ndim == 0 and torch.isfinite(out.loss)
    assert out.post.feature().shape == (2, 5, wm.rssm.feature_dim)
    assert out.embed.shape == (2, 5, wm.embed_dim)
    assert ("mask_loss" in out.metrics) == (name == "focus")
    assert ("image_loss" in out.metrics) == (name == "dreamer")


def _segmentation(objects: int) -> torch.Tensor:
    seg = torch.full((2, 64, 64), objects)
    for i in range(objects):
        seg[:, 10 * i : 10 * i + 8, 5:20] = i
    return seg


def test_masked_recon_ignores_pixels_outside_each_mask():
    torch.manual_seed(0)
    seg = _segmentation(2)
    image = torch.randn(2, 4, 64, 64)
    prediction = torch.randn(2, 3, 4, 64, 64, requires_grad=True)
    loss = masked_recon_loss(prediction, image, seg)
    (grad,) = torch.autograd.grad(loss, prediction)
    masks = F.one_hot(seg, 3).movedim(-1, 1)[:, :, None].expand_as(prediction).bool()
    assert grad[~masks].abs().max() == 0
    changed = prediction.detach().clone()
    changed[~masks] = 1e3
    changed.requires_grad_(True)
    loss2 = masked_recon_loss(changed, image, seg)
    (grad2,) = torch.autograd.grad(loss2, changed)
    torch.testing.assert_close(loss, loss2)
    torch.testing.assert_close(grad, grad2)


def test_mask_loss_perfect_and_uniform():
    seg = _segmentation(2)
    perfect = 30.0 * F.one_hot(seg, 3).movedim(-1, 1).float()
    assert mask_loss(perfect, seg).item() < 1e-3
    uniform = torch.zeros(2, 3, 64, 64)
    assert mask_loss(uniform, seg).item() == pytest.approx(64 * 64 * math.log(3), rel=1e-5)
