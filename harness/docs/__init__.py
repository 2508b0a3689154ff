"""``harness docs``: the figures of the README and of the user's guide
(``docs/``), generated from committed measurements and from the code.

No figure in them is typed by hand. The README and the guide's pages (its
"What it measures here" page above all, and the reference pages of
harness.guide) hold generated blocks::

    <!-- generated: NAME -->
    ...
    <!-- /generated -->

and each block is rendered from files that a command wrote from a real run:

- ``bench``: ``reports/baselines/bench.json``, written by
  ``harness bench all --json --out reports/baselines/bench.json``;
- ``paper``: ``reports/baselines/paper/summary.csv`` and ``measured.json``,
  copied from a finished run of ``scenes/campaigns/paper.toml`` by
  ``harness docs record paper RUN_DIR``; ``paper-gnss-denied`` likewise from
  ``reports/baselines/paper_gnss_denied/`` (a run of paper_gnss_denied.toml);
- ``generalisation``: ``reports/baselines/generalisation/episodes.csv`` (the
  run's rows, reduced to the columns the block needs) and ``measured.json``,
  copied from a finished run of ``scenes/campaigns/generalisation.toml`` by
  ``harness docs record generalisation RUN_DIR``; its targets are
  judged from those rows when the block is rendered;
- ``detector``: the held-out evaluation stored in ``models/stage2/*.pt`` by
  ``harness train stage2``.

Each block states the date and command of its measurement from the file's
own metadata. ``harness docs write`` regenerates the blocks (and
``models/MODEL_CARD.md``) in place; ``harness docs check`` exits 1 naming
each block that differs from what the files give.

The package, one module a job:

- ``engine``: finding, rendering, checking and rewriting the blocks;
- ``registry``: every block's name and renderer (RENDERERS), from the families;
- one module per block family, each with its columns, targets, loader,
  renderer and its ``BLOCKS``: ``bench``, ``paper``, ``detector``,
  ``generalisation``, ``calm``, ``moving``, ``obstacles``, ``external``,
  ``verify``, ``constants``, ``pem`` (and harness.guide for the reference pages);
- ``recording``: a finished run kept as a block's measurement (``record_*``);
- ``rows`` and ``fmt``: what the families share, a recorded table's loading and
  judging, and the formatting of a figure;
- ``sources``: where the documents and measurements live;
- ``cli``: the ``harness docs`` command and its subcommands.

This file imports none of them (a package that imported its modules would be
in an import cycle with each): import the module that has what you need,
``from harness.docs.engine import stale_documents``.
"""
