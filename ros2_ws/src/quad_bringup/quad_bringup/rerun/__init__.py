"""quadstack recordings in Rerun.

Modules: ``decoder`` (MCAP -> per-topic columns, column-wise CDR decoding), ``run_data``
(RunData: a run as arrays, read_run), ``convert`` (log_run and convert: a RunData as an .rrd
with the replay layout), ``importer`` (Rerun's own MCAP importer with the shipped layout,
headless screenshots), ``blueprint`` (the two layouts and the shipped quadstack.rbl) and
``constants`` (application ids and timelines, shared by all of them).
"""
