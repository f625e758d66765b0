# conda / Binder environment: `conda env create -f environment.yml`
name: multiped-lite
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r requirements-dev.txt
      - -e .
