# Conda environment of every rule, for cluster users running with --sdm conda.
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r ../requirements.txt
      - -e ..
