"""`lcsac rollout`: episodes of a trained agent to look at.

Point tasks (`lcsac/PointGoal-v0`, `lcsac/PointDynamics-v0`) give one picture of every episode's trajectory
coloured by its hidden task, goals marked, so that identify-then-go (or its absence) shows at a glance.
MuJoCo and Meta-World give a video rendered offscreen (MuJoCo's EGL or OSMesa backend, `MUJOCO_GL`), with the
step, the return so far and the hidden task written on every frame: an H.264 MP4, or a GIF where asked.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np

from lcsac.envs.point_dynamics import PointDynamicsEnv
from lcsac.envs.point_goal import PointGoalEnv
from lcsac.evaluation.policy import Policy
from lcsac.figures import pyplot


class RenderingUnavailable(RuntimeError):
    """No OpenGL backend for offscreen rendering; the message says what to install."""


@dataclass
class Episode:
    observations: list[np.ndarray] = field(default_factory=list)  # s_0 … s_T
    rewards: list[float] = field(default_factory=list)
    tasks: list[np.ndarray] = field(default_factory=list)  # the hidden task in force at each step
    infos: list[dict] = field(default_factory=list)
    frames: list[np.ndarray] = field(default_factory=list)

    @property
    def total(self) -> float:
        return float(sum(self.rewards))


def is_point_task(env: gym.Env) -> bool:
    return isinstance(env.unwrapped, PointGoalEnv | PointDynamicsEnv)


def run_episodes(policy: Policy, env: gym.Env, episodes: int, render=None) -> list[Episode]:
    """`episodes` episodes of `policy` on `env`; `render(env)` (if given) makes a frame after every step."""
    out = []
    for _ in range(episodes):
        ep = Episode()
        obs, info = env.reset()
        policy.reset(obs)
        ep.observations.append(obs)
        ep.infos.append(info)
        if render is not None:
            ep.frames.append(render(env))
        done = False
        while not done:
            action = policy.act(obs)
            if "hidden_task" in info:
                ep.tasks.append(np.ravel(info["hidden_task"]))
            obs, reward, terminated, truncated, info = env.step(action)
            ep.observations.append(obs)
            ep.rewards.append(float(reward))
            ep.infos.append(info)
            if render is not None:
                ep.frames.append(render(env))
            done = terminated or truncated
            if not done:
                policy.observe(reward, obs)
        out.append(ep)
    return out


def plot_point_trajectories(episodes: list[Episode], env: gym.Env, title: str):
    """Every episode's path from the origin, coloured by its hidden task; goals as stars."""
    plt = pyplot()

    base = env.unwrapped
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    dynamics = isinstance(base, PointDynamicsEnv)
    cmap = plt.get_cmap("hsv" if dynamics else "viridis")
    for ep in episodes:
        path = np.array([o[:2] for o in ep.observations])
        if dynamics:  # colour: the hidden rotation, -180 … 180 degrees
            value = (ep.infos[0]["angle"] + 180) / 360
            goal = np.asarray(ep.observations[0][2:4]) if base.visible_goal else np.array([0.0, 1.0])
        else:  # colour: which goal, by its angle on the half circle
            goal = np.asarray(ep.infos[0]["hidden_task"])
            value = math.atan2(goal[1], goal[0]) / math.pi
        color = cmap(value)
        ax.plot(path[:, 0], path[:, 1], "-", color=color, lw=1.2, alpha=0.85)
        ax.plot(*goal, marker="*", ms=14, color=color, markeredgecolor="k")
    ax.plot(0, 0, "ko", ms=5)
    if not dynamics:
        for g in base.goals:
            ax.plot(*g, marker="*", ms=8, color="none", markeredgecolor="0.6")
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    colour = "hidden rotation of the action (hsv: -180 to 180 degrees)" if dynamics else "hidden goal"
    ax.set_title(f"{title}\ncolour: {colour}; stars: goals", fontsize=9)
    fig.tight_layout()
    return fig


def offscreen_renderer(env: gym.Env, width: int = 320, height: int = 240):
    """A function env -> RGB frame, from MuJoCo's offscreen renderer on the env's model and data."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    inner = env.unwrapped
    inner = getattr(inner, "_env", inner)  # Meta-World tasks keep the MuJoCo env inside
    if not hasattr(inner, "model") or not hasattr(inner, "data"):
        raise RenderingUnavailable(f"{type(inner).__name__} is not a MuJoCo environment: nothing to render")
    try:
        import mujoco

        renderer = mujoco.Renderer(inner.model, height, width)
    except Exception as e:  # no GL backend: the error is the backend's own
        raise RenderingUnavailable(
            f"no OpenGL backend for offscreen rendering (MUJOCO_GL={os.environ['MUJOCO_GL']}: "
            f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}); install EGL (Debian: libegl1 "
            "libgl1-mesa-dri) or OSMesa (libosmesa6, then MUJOCO_GL=osmesa)") from None

    camera = _camera(mujoco, inner.model)

    flip = isinstance(camera, str)  # Meta-World's scene cameras look at the table upside down

    def render(_env: gym.Env) -> np.ndarray:
        renderer.update_scene(inner.data, camera=camera)
        frame = renderer.render()
        return (frame[::-1] if flip else frame).copy()

    render.close = renderer.close  # type: ignore[attr-defined]
    return render


def _camera(mujoco, model):
    """A named scene camera where the model has one (Meta-World's `corner`), else one that follows the
    robot's root body (MuJoCo locomotion: the agent stays in the picture as it runs)."""
    for name in ("corner", "corner2", "corner3"):
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name) >= 0:
            return name
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = 1 if model.nbody > 1 else 0
    camera.distance, camera.elevation, camera.azimuth = 1.2 * model.stat.extent, -20.0, 90.0
    return camera


def annotate(episode: Episode) -> list:
    """The episode's frames as PIL images with the step, the return so far and the hidden task."""
    from PIL import Image, ImageDraw

    images, total = [], 0.0
    for t, frame in enumerate(episode.frames):
        if t > 0:
            total += episode.rewards[t - 1]
        image = Image.fromarray(frame)
        draw = ImageDraw.Draw(image)
        task = episode.infos[t].get("hidden_task")
        task_text = "" if task is None else "task " + " ".join(f"{v:.2f}" for v in np.ravel(task))
        draw.rectangle([0, 0, image.width, 14], fill=(0, 0, 0))
        draw.text((3, 2), f"step {t}  return {total:.1f}  {task_text}", fill=(255, 255, 255))
        images.append(image)
    return images


VIDEO_FORMATS = (".mp4", ".gif")


def write_video(episodes: list[Episode], path: Path, fps: int = 30) -> int:
    """All episodes' annotated frames, one after another, as one video: H.264 MP4 (through imageio-ffmpeg's
    own FFmpeg; about 1/30 of the GIF's size) or, for a `.gif` path, a GIF. Returns the number of frames."""
    from lcsac.atomic import replacing

    images = [image for ep in episodes for image in annotate(ep)]
    with replacing(path) as tmp:
        if path.suffix == ".gif":
            images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                           duration=round(1000 / fps), loop=0)
        else:
            import imageio_ffmpeg

            width, height = images[0].size  # yuv420p wants even sides: an odd one is padded by FFmpeg's filter
            writer = imageio_ffmpeg.write_frames(str(tmp), (width, height), fps=fps, codec="libx264",
                                                 pix_fmt_out="yuv420p", macro_block_size=2, quality=None,
                                                 output_params=["-crf", "28", "-preset", "medium",
                                                                "-movflags", "+faststart", "-f", "mp4"])
            writer.send(None)
            for image in images:
                writer.send(np.ascontiguousarray(np.asarray(image.convert("RGB"))))
            writer.close()
    return len(images)
