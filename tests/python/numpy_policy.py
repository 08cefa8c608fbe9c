#!/usr/bin/python3
"""A deterministic numpy policy for the wiser module's tests: the same class evaluated in-process
(wiser.evaluate) and over the socket (`python3 numpy_policy.py --port 0`, wiser_policy.serve).

Its chunks depend on the state, the step, the pixels and the TCP pose (a requested optional
observation), so any difference in what the two paths observe changes the actions.
"""
import argparse

import numpy as np

import wiser_policy


class NumpyPolicy(wiser_policy.BasePolicy):
    def __init__(self):
        super().__init__({"replan_steps": 10, "wiser/observations": ["tcp_pose"],
                          "wiser/episode_events": True, "policy": "numpy-test"})
        self.resets = 0

    def reset(self, info):
        self.resets += 1

    def infer(self, obs):
        state = obs["observation/state"].astype(np.float64)
        brightness = float(obs["observation/image"].mean()) / 255.0
        wrist = float(obs["observation/wrist_image"][::8, ::8].mean()) / 255.0
        z = float(obs["observation/tcp_pose"][2])
        step = obs["wiser/step"]
        chunk = np.empty((10, 8), np.float32)
        for r in range(10):
            phase = 0.1 * (step + r) + brightness + wrist + z
            chunk[r, :7] = state[:7] + 0.05 * np.sin(phase + np.arange(7))
            chunk[r, 7] = 1.0 if (step + r) < 60 else -1.0
        return {"actions": chunk}


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--port", type=int, default=0)
    wiser_policy.serve(NumpyPolicy, port=parser.parse_args().port)
