"""One run: the components built from a scenario (``build``), the closed loop (``closed_loop``), its metrics,
its recording and the replayed pictures of a recording (``render``)."""
