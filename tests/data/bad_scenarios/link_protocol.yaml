seed: 1
patches: []
link: {rtt_s: 1.0, loss: 0.1, protocol: serial}
