towers: [
