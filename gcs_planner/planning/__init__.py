"""Path planners behind one interface: classic RRT, the article's layered RRT, ours."""
