// The layering link check: linked with one floor of core whole (every object file of it) and
// only the floors it declares below it, so a call into a higher floor fails the link.
int main() { return 0; }
