# Mutation testing of a sample of the extended set (issue 27), manual or weekly. Not part of .ci/run
# (which CI runs on every change and must stay within 90 minutes): a whole extended run takes hours
# on 2 cores, the 2026-12-18 sample of its 30 modules about 85 min of mutmut at rates 1/2-1/20
# (docs/development.md, "Mutation score"). The job fails when a sampled module's
# score over its non-equivalent mutants is under 90 %, or when mutmut itself fails.
name: mutation-sample
on:
  workflow_dispatch:
    inputs:
      every:
        description: "run every N-th mutant of each module"
        default: "10"
      modules:
        description: "comma-separated modules (tools/mutation_stage.py MODULES); empty = the whole extended set"
        default: ""
  schedule:
    - cron: "17 3 * * 1"     # Mondays 03:17 UTC
jobs:
  mutation-sample:
    runs-on: ubuntu-latest
    timeout-minutes: 180
    env:
      MPLBACKEND: Agg
      HHD_REQUIRE_ENGINES: mujoco,pybullet
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - run: pip install -e ".[test,mutation]"
      - name: mutmut on a 1/N sample of every extended module (offset = ISO week, so samples rotate)
        run: |
          every="${{ github.event.inputs.every || '10' }}"
          mods="${{ github.event.inputs.modules || '' }}"
          offset=$(( 10#$(date +%V) % every ))      # 10#: week "08" is not octal
          if [ -n "$mods" ]; then sel="--modules $mods"; else sel="--set extended"; fi
          python tools/mutation_stage.py "$RUNNER_TEMP/hhd-mut" $sel --run --every "$every" --offset "$offset"
      - if: always()
        uses: actions/upload-artifact@v4
        with:
          name: mutation-sample
          path: ${{ runner.temp }}/hhd-mut/*/run.json
