"""Schedulers behind one interface (:class:`teamserver.schedulers.base.Scheduler`)."""
