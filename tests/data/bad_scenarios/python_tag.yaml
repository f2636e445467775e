seed: 1
patches: !!python/object/apply:os.system ["echo x"]
