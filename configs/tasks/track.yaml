# Tracking circles, figure-eights and lines with the textbook's two-link arm.
id: armgym/Track-v0
kwargs: {}
