// Debian's libsystemc.so carries a main() that calls sc_main(), so every
// program linked with it must define the symbol; gpusim has its own main()
// and never calls this one.
extern "C" int sc_main(int, char**) {
    return 1;
}
