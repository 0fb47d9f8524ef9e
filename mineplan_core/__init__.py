"""MinePlan's core: plans every ore train's path through space and time.

The stages, in the order a scenario passes through them:

- `model/`    scenario file → network → legs → time-space network → MIP arrays
- `solve/`    first plan, priority orders, large-neighbourhood search, the whole MIP
              (HiGHS directly, or Pyomo); one entry point, `solve.plan_scenario`
- `results/`  timetables, the independent validator, KPIs, every output file
- `plots/`    every figure
- `online/`   the rolling re-planning cycle, the shift simulator, publication
- `store/`, `experiments/`, `ui/`   saved work and roles, what-if sweeps, the dashboard's
              helpers (the pages in `pages/` only lay out)
"""
