"""Residual RL's start: the policy's mean action exactly zero, so the first rollouts are the
reference controller's own (plus the exploration noise, bounded by the residual's scale)."""

from __future__ import annotations

from typing import Any


def _last_linear(head: Any):
    """``head`` if it is a ``Linear``, else the last ``Linear`` of a ``Sequential`` (TD3's
    ``Linear`` then ``Tanh``); ``None`` otherwise."""
    import torch.nn as nn

    if isinstance(head, nn.Sequential):
        head = next((layer for layer in reversed(head) if isinstance(layer, nn.Linear)), None)
    return head if isinstance(head, nn.Linear) else None


def mean_action_layers(model: Any) -> list:
    """The last linear layer(s) of the actor's mean action: PPO/A2C's ``policy.action_net``;
    SAC/TQC/CrossQ's ``actor.mu``; TD3's ``actor.mu`` and ``actor_target.mu``. ``ValueError``
    for a model without one."""
    policy = model.policy
    if hasattr(policy, "action_net"):
        heads = [policy.action_net]
    else:
        heads = [getattr(getattr(policy, name, None), "mu", None) for name in ("actor", "actor_target")]
        heads = [head for head in heads if head is not None]
    layers = [_last_linear(head) for head in heads]
    if not layers or None in layers:
        raise ValueError(f"{type(model).__name__}: no linear mean-action layer to start the residual at zero")
    return layers


def start_at_zero(model: Any) -> None:
    """Zero the weights and bias of the actor's mean-action layer(s), so the deterministic
    residual is 0 for every observation (the squashed policies' tanh(0) is 0 too)."""
    import torch

    with torch.no_grad():
        for layer in mean_action_layers(model):
            layer.weight.zero_()
            layer.bias.zero_()
