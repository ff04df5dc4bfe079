"""``rcll drill``: robustness drills, the seeded match with and without one fault (a crashed
process, lossy referee-box channels, a cut or slow link), and the table of what the fault cost;
``rcll relay``: the drills' fault relays as a program of their own."""
