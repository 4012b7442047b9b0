from hyperpalm_modes.service import main

if __name__ == "__main__":
    main()
