# bad input: an alias inside the node it names
a: &a [*a]
objects: [{primitive: cube}]
