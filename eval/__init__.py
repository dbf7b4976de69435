"""Evaluation harness for HetSwarm-MARL, run from the repository root as ``python -m eval``.

- ``cli``: the command line; ``app.execute_run``: one run end to end (resumable).
- ``tasks``/``policies``/``episode``: what to run, policy SPECs, one episode and its record.
- ``runner``/``ray_backend``: local process pool or Ray; ``store``: ``episodes.jsonl`` + run.json.
- ``summary``/``stats``: summary rows with 95 % CIs; ``figures``/``plots``/``video``: pictures.
- ``paper``: ``python -m eval paper`` and ``paper_report.md``; ``bench``: episodes per minute.
"""
