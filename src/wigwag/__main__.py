from wigwag.cli import main

main()
