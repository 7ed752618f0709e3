"""PPO on the native batched ``UCPR-v0`` vector env, in one file (CleanRL style).

``gymnasium.make_vec("UCPR-v0", num_envs=N)`` returns the native batched env (its default
autoreset mode is ``NEXT_STEP``), wrapped with Gymnasium's own vector wrappers. One line per
iteration: steps so far, steps/s, mean episodic return of the episodes that ended in it.

    python examples/cleanrl_ppo.py --total-timesteps 20000

Needs torch (``pip install torch``); nothing of SB3.
"""

from __future__ import annotations

import argparse
import random
import time

import gymnasium as gym
import numpy as np
import torch
from gymnasium.wrappers import vector as vw
from torch import nn

import ucpr_gym  # noqa: F401  (registers the environments)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env-id", default="UCPR-v0", help="an id with a native vector env")
    p.add_argument("--num-envs", type=int, default=8)
    p.add_argument("--num-steps", type=int, default=128, help="steps per env per rollout")
    p.add_argument("--total-timesteps", type=int, default=20_000)
    p.add_argument("--max-episode-steps", type=int, default=None, help="default: the env's")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--learning-rate", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--num-minibatches", type=int, default=4)
    p.add_argument("--update-epochs", type=int, default=4)
    p.add_argument("--clip-coef", type=float, default=0.2)
    p.add_argument("--ent-coef", type=float, default=0.0)
    p.add_argument("--vf-coef", type=float, default=0.5)
    p.add_argument("--max-grad-norm", type=float, default=0.5)
    args = p.parse_args(argv)
    for name in ("num_envs", "num_steps", "total_timesteps", "num_minibatches", "update_epochs"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    if args.max_episode_steps is not None and args.max_episode_steps < 1:
        p.error(f"--max-episode-steps must be >= 1, got {args.max_episode_steps}")
    if not args.learning_rate > 0:
        p.error(f"--learning-rate must be > 0, got {args.learning_rate}")
    return args


def make_envs(args: argparse.Namespace) -> gym.vector.VectorEnv:
    kwargs = {} if args.max_episode_steps is None else {"max_episode_steps": args.max_episode_steps}
    envs = gym.make_vec(args.env_id, num_envs=args.num_envs, **kwargs)
    envs = vw.RecordEpisodeStatistics(envs)
    envs = vw.ClipAction(envs)
    envs = vw.NormalizeObservation(envs)
    envs = vw.NormalizeReward(envs, gamma=args.gamma)
    return envs


def layer(n_in: int, n_out: int, std: float = np.sqrt(2)) -> nn.Linear:
    lin = nn.Linear(n_in, n_out)
    nn.init.orthogonal_(lin.weight, std)
    nn.init.zeros_(lin.bias)
    return lin


class Agent(nn.Module):
    """Separate tanh MLPs for the value and the Gaussian policy mean; state-independent std."""

    def __init__(self, n_obs: int, n_act: int):
        super().__init__()
        self.critic = nn.Sequential(
            layer(n_obs, 64), nn.Tanh(), layer(64, 64), nn.Tanh(), layer(64, 1, 1.0)
        )
        self.actor_mean = nn.Sequential(
            layer(n_obs, 64), nn.Tanh(), layer(64, 64), nn.Tanh(), layer(64, n_act, 0.01)
        )
        self.actor_logstd = nn.Parameter(torch.zeros(1, n_act))

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(obs).squeeze(-1)

    def act(self, obs: torch.Tensor, action: torch.Tensor | None = None):
        mean = self.actor_mean(obs)
        dist = torch.distributions.Normal(mean, self.actor_logstd.expand_as(mean).exp())
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action).sum(-1), dist.entropy().sum(-1), self.value(obs)


def advantages(rewards, values, next_value, terminated, done, gamma, lam):
    """GAE over a rollout of shape (T, N) under ``NEXT_STEP`` autoreset.

    A step that ends an episode (``done``) returns that episode's *last* observation, stored as
    the next step's observation: so the value of the next observation is exactly the bootstrap
    a truncated episode needs, and a terminated one gets none (``1 - terminated``). The step
    after a done is the reset step (reward 0, action ignored, it maps the last observation to
    the new episode's first): the recursion is cut at the done (``1 - done``), so nothing is
    bootstrapped across it, and the caller drops the reset steps from the loss.
    """
    adv = torch.zeros_like(rewards)
    last = torch.zeros_like(next_value)
    for t in reversed(range(rewards.shape[0])):
        nxt = values[t + 1] if t + 1 < rewards.shape[0] else next_value
        delta = rewards[t] + gamma * nxt * (1.0 - terminated[t]) - values[t]
        last = delta + gamma * lam * (1.0 - done[t]) * last
        adv[t] = last
    return adv


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    torch.set_num_threads(1)  # small MLPs: one thread is fastest and deterministic
    random.seed(args.seed)
    # The envs draw from their own RNGs (seeded by reset below); these are for anything else.
    np.random.seed(args.seed)  # noqa: NPY002
    torch.manual_seed(args.seed)

    envs = make_envs(args)
    n_obs = int(np.prod(envs.single_observation_space.shape))
    n_act = int(np.prod(envs.single_action_space.shape))
    agent = Agent(n_obs, n_act)
    optimizer = torch.optim.Adam(agent.parameters(), lr=args.learning_rate, eps=1e-5)

    T, N = args.num_steps, args.num_envs
    obs_buf = torch.zeros((T, N, n_obs))
    act_buf = torch.zeros((T, N, n_act))
    logp_buf, val_buf, rew_buf = (torch.zeros((T, N)) for _ in range(3))
    term_buf, done_buf, valid_buf = (torch.zeros((T, N)) for _ in range(3))

    obs, _ = envs.reset(seed=args.seed)
    next_obs = torch.as_tensor(obs, dtype=torch.float32)
    reset_next = np.zeros(N, dtype=bool)  # sub-envs whose next step is the autoreset step
    iterations = max(1, args.total_timesteps // (T * N))
    global_step, start = 0, time.time()
    for iteration in range(1, iterations + 1):
        returns, lengths = [], []
        for t in range(T):
            obs_buf[t] = next_obs
            valid_buf[t] = torch.as_tensor(~reset_next, dtype=torch.float32)
            with torch.no_grad():
                action, logp, _, value = agent.act(next_obs)
            act_buf[t], logp_buf[t], val_buf[t] = action, logp, value
            obs, reward, terminated, truncated, infos = envs.step(action.numpy())
            global_step += N
            rew_buf[t] = torch.as_tensor(reward, dtype=torch.float32)
            term_buf[t] = torch.as_tensor(terminated, dtype=torch.float32)
            reset_next = np.logical_or(terminated, truncated)
            done_buf[t] = torch.as_tensor(reset_next, dtype=torch.float32)
            next_obs = torch.as_tensor(obs, dtype=torch.float32)
            if "episode" in infos:
                ended = infos["_episode"]
                returns += infos["episode"]["r"][ended].tolist()
                lengths += infos["episode"]["l"][ended].tolist()

        with torch.no_grad():
            next_value = agent.value(next_obs)
        adv = advantages(
            rew_buf, val_buf, next_value, term_buf, done_buf, args.gamma, args.gae_lambda
        )
        ret = adv + val_buf

        keep = valid_buf.reshape(-1).bool()  # drop the autoreset steps
        b_obs, b_act = obs_buf.reshape(-1, n_obs)[keep], act_buf.reshape(-1, n_act)[keep]
        b_logp, b_adv = logp_buf.reshape(-1)[keep], adv.reshape(-1)[keep]
        b_ret = ret.reshape(-1)[keep]
        batch = b_obs.shape[0]
        mb = max(1, batch // args.num_minibatches)
        for _ in range(args.update_epochs):
            order = torch.randperm(batch)
            for lo in range(0, batch, mb):
                idx = order[lo : lo + mb]
                _, logp, entropy, value = agent.act(b_obs[idx], b_act[idx])
                ratio = (logp - b_logp[idx]).exp()
                a = b_adv[idx]
                if len(idx) > 1:
                    a = (a - a.mean()) / (a.std() + 1e-8)
                pg_loss = torch.max(
                    -a * ratio, -a * ratio.clamp(1 - args.clip_coef, 1 + args.clip_coef)
                ).mean()
                v_loss = 0.5 * ((value - b_ret[idx]) ** 2).mean()
                loss = pg_loss - args.ent_coef * entropy.mean() + args.vf_coef * v_loss
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                optimizer.step()

        sps = global_step / (time.time() - start)
        episodes = (
            f"episodes={len(returns)} return={np.mean(returns):.4f} length={np.mean(lengths):.1f}"
            if returns
            else "episodes=0"
        )
        print(
            f"iteration={iteration} global_step={global_step} sps={sps:.0f} "
            f"{episodes} v_loss={v_loss.item():.6f}",
            flush=True,
        )
    envs.close()


if __name__ == "__main__":
    main()
