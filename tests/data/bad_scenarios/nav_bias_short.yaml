seed: 1
patches: []
nav: {bias_m: [2.0], noise_std_m: 0.5}
