"""The shared referee plumbing: the runner's seat at the referee box's TCP port (``client``: name
the teams, start the game, switch phases, reconnect), what the referee box last told it
(``view``), what it saw of a game for a summary without a game report (``tcp_record``), and a
real referee box's console tallied per team (``refbox_stdout``)."""
