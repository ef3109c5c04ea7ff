# The software of every rule, for `snakemake --software-deployment-method conda`
# (e.g. on a cluster). Locally, `./run workflow` uses the exact versions of
# uv.lock in .venv/ instead, and snakemake ignores this file.
name: carefulness
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -e ../..
