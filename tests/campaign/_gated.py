"""The paper's controller behind a gate, for kill tests of real episodes
(tests/campaign/test_campaign_episodes.py). Apart from _tasks so that the
seeded task's workers do not import the controller's dependencies."""

from __future__ import annotations

import os

from _tasks import gate_spec, wait_at

from harness.guidance.controller import PaperController


class GatedPaperController(PaperController):
    """The paper's controller, unchanged but for a gate in ``reset``: under
    ``HARNESS_TEST_HOLD="K:PATH"`` the first K episodes to reset fly (each
    claims a slot file PATH.slotI, created exclusively: atomic across worker
    processes) and every later one waits at the gate (_tasks.wait_at) until
    the test releases it. A stack cannot know its episode's index, so the
    count is of resets."""

    def reset(self, ctx) -> None:
        gate = gate_spec()
        if gate:
            k, path = gate
            for i in range(k):
                try:
                    os.close(os.open(f"{path}.slot{i}", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
                    break
                except FileExistsError:
                    continue
            else:
                wait_at(path)
        super().reset(ctx)
