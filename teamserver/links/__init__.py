"""The teamserver's asyncio links: the referee box's UDP channels and the robots' TCP server."""
