"""Names shared by the Rerun side: application ids and timelines.

Both the converter (quad_bringup.rerun.convert, .importer) and the layouts
(quad_bringup.rerun.blueprint) need them, so they live here and neither imports the other
for them.
"""

#: Application id of the recordings quad_bringup.rerun.convert writes (their layout is embedded).
APPLICATION_ID = 'quadstack_replay'
#: Application id the shipped MCAP layout (quadstack.rbl) applies to: Rerun's own MCAP import.
MCAP_APPLICATION_ID = 'quadstack'
#: Timelines of a converted recording: simulated time (header stamps, s) and reception wall time.
SIM_TIME = 'sim_time'
LOG_TIME = 'log_time'
#: The header-stamp timeline of Rerun's own MCAP importer.
IMPORTER_TIMELINE = 'ros2_timestamp'
