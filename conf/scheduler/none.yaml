interval: step
factory: null
