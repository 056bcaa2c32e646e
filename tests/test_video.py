"""RecordVideo (issue 11.10): a short video to disk; render_fps follows the simulated time."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import releq_gym
from releq_gym.envs import PLAYBACK_SPEED, render_fps

pytest.importorskip("moviepy")
pytest.importorskip("matplotlib")

IDS = list(releq_gym.env_ids())


@pytest.mark.parametrize("env_id", IDS)
def test_render_fps_is_real_time(env_id):
    for steps_per_period in (64, 128):
        env = gym.make(env_id, steps_per_period=steps_per_period, render_mode="rgb_array")
        fps = env.metadata["render_fps"]
        dt = env.unwrapped.dt
        assert fps == render_fps(steps_per_period)
        assert fps * dt == pytest.approx(PLAYBACK_SPEED)  # one video second = PLAYBACK_SPEED time
        assert PLAYBACK_SPEED == 1.0 and fps == pytest.approx(steps_per_period / (2 * math.pi))


@pytest.mark.parametrize("env_id", IDS)
def test_record_video_writes_a_playable_file(env_id, tmp_path):
    from moviepy import VideoFileClip

    env = gym.wrappers.RecordVideo(
        gym.make(env_id, render_mode="rgb_array", max_episode_steps=20),
        video_folder=str(tmp_path / "videos"),
        episode_trigger=lambda episode: True,
        disable_logger=True,
    )
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        done = terminated or truncated
    env.close()
    videos = sorted((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 0
    with VideoFileClip(str(videos[0])) as clip:
        assert clip.fps == pytest.approx(render_fps(64), rel=1e-2)
        # 21 frames (reset + 20 steps) at 1/dt per second: 21 dt seconds of video
        assert clip.duration == pytest.approx(21 * 2 * math.pi / 64, abs=0.15)
        frame = clip.get_frame(0)
        assert frame.shape == (400, 400, 3) and np.asarray(frame).std() > 0
