"""``rcll flood``: hostile input on every listening socket of every service (seeded frames, paced
UDP, short and stalling TCP connections) while each socket's legitimate client goes on, and the
verdict whether each socket held (counted, lived, kept its memory, served its client)."""
