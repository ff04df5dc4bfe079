"""The shared process plumbing of every run (match, sweep, drills, flood): child processes with
their output in a file, started until their own log says they listen and stopped gently, then
firmly; the ports of a run and whether they are free before anything starts."""
