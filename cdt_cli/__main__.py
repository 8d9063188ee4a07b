from cdt_cli.cli import main

main()
