# Best-known solutions of the generated split maps (quad_planner.maps attaches them to
# resolve_map('generated/<split>/<i>').best_known): the best plan of a long-budget search
# over several algorithms and seeds, written by bench/best_known.py --write (see 'how').
# cost: eq. 18 as implemented (1.0 = the straight line's length); length: m, smoothed path.
maps:
  generated/test/0:
    cost: 1.02999
    length: 1043.1
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (hamt_aisl_pso seed 0): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms
      hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/1:
    cost: 1.04109
    length: 939.4
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (pso seed 1): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/2:
    cost: 1.0211
    length: 859.1
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (pso seed 0): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/3:
    cost: 1.02663
    length: 1007.3
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (hamt_aisl_pso seed 1): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms
      hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/4:
    cost: 1.01685
    length: 994.4
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (hamt_aisl_pso seed 1): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms
      hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/5:
    cost: 1.03039
    length: 990.0
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (hamt_aisl_pso seed 1): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms
      hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/6:
    cost: 1.04026
    length: 954.4
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (hamt_aisl_pso seed 1): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms
      hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/7:
    cost: 1.0479
    length: 978.5
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (hamt_aisl_pso seed 1): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms
      hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/8:
    cost: 1.06379
    length: 1130.8
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (aisl_pso seed 1): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms
      hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/9:
    cost: 1.05645
    length: 1016.2
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (pso seed 0): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/10:
    cost: 1.03752
    length: 1038.3
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (hamt_aisl_pso seed 0): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms
      hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/11:
    cost: 1.02342
    length: 947.7
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (aisl_pso seed 0): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms
      hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/12:
    cost: 1.02843
    length: 838.3
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (hamt_aisl_pso seed 0): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms
      hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/13:
    cost: 1.02899
    length: 841.3
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (pso seed 1): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/14:
    cost: 1.02489
    length: 974.7
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (pso seed 0): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/15:
    cost: 1.02742
    length: 1008.3
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (pso seed 0): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/16:
    cost: 1.02668
    length: 899.3
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (hamt_aisl_pso seed 1): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms
      hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/17:
    cost: 1.03365
    length: 1050.6
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (aisl_pso seed 0): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms
      hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/18:
    cost: 1.02867
    length: 1057.4
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (hamt_aisl_pso seed 1): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms
      hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
  generated/test/19:
    cost: 1.02388
    length: 969.3
    how: 'best of hamt_aisl_pso, damt_pso, aisl_pso, pso, ga, aco at 10x the paper iterations (hamt_aisl_pso seed 1): python bench/best_known.py --split test --generated-only --factor 10 --seeds 2 --algorithms
      hamt_aisl_pso,damt_pso,aisl_pso,pso,ga,aco'
