from rcll_cli import main

main()
