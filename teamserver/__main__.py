from teamserver.cli import main

main()
