"""Evaluation harness for HetSwarm-MARL, run from the repository root as ``python -m eval``.

- ``cli``: the command line; ``app.execute_run``: one run end to end (resumable).
- ``tasks``/``policies``/``episode``: what to run, policy SPECs, one episode and its record.
- ``runner``/``ray_backend``: local process pool or Ray; ``store``: ``episodes.jsonl`` + run.json
  (keyed records, one run at a time per directory: ``flock`` on ``DIR/.lock``).
- ``provenance``: ``software.json``, the package versions and machine behind a run's records.
- ``fingerprint``: content digests of scenario files and model folders (part of a run's identity).
- ``summary``/``stats``: summary rows with 95 % CIs; ``figures``/``plots``/``video``: pictures.
- ``paper``: ``python -m eval paper`` and ``paper_report.md``; ``bench``: episodes per minute.
"""
