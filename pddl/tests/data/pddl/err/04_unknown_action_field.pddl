; expect: 6:5 expected `:parameters`, `:precondition`, `:effect` or `)`, found `:pre`
(define (domain blocks)
  (:predicates (on ?x ?y) (clear ?x))
  (:action unstack
    :parameters (?x ?y)
    :pre (on ?x ?y)
    :effect (clear ?y)))
