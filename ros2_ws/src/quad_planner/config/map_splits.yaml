# Named map sets for tuning and reporting (read by quad_planner.maps: list_maps, resolve_map).
#
# train: the only maps any algorithm setting may be tuned on.
# test:  held-out maps that no setting is tuned on; reported results come from these.
# A generated map is named generated/<split>/<i>: the i-th seed of its split's range
# (i = 0 .. count - 1), drawn by quad_planner.mapgen.generate with the generator settings
# below (MapGenConfig fields; the rest keep their defaults).  The seed ranges must not
# overlap and no bundled map may be in both splits; quad_planner.maps checks both.
#
# The generator settings make these maps harder than the default map: four tall columns
# (body above the 180 m ceiling) stand across the straight start-goal line, 40 % of the
# other cylinders are tall too, and half of the other obstacles crowd a 220 m band around
# the line.
generator:
  line_obstacles: 4
  tall_fraction: 0.4
  clutter_density: 0.5
  clutter_band: 220.0
splits:
  train:
    description: generated maps for tuning algorithm settings (seeds 1000-1049)
    generated: {first_seed: 1000, count: 50}
  test:
    description: held-out maps, never tuned on (bundled baffles, decoy and ridge; seeds 5000-5019)
    bundled: [baffles, decoy, ridge]
    generated: {first_seed: 5000, count: 20}
